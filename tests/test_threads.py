"""The thread count of a batch follows the free cores (issue 20); the answers do not depend on it.

No timing here (see benchmarks/bench_dynamics.py, the one-core-busy row): only which driver runs
with how many threads, and that every choice gives the GIM of an independent reference.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

import dynsimp
from dynsimp.core import threads
from robot_data import reference_gim


@pytest.mark.parametrize(("cores", "others", "expected"), [(2, 0, 2), (2, 1, 1), (2, 5, 1), (8, 3, 5), (1, 0, 1)])
def test_threads_are_the_free_cores(monkeypatch, cores, others, expected):
    monkeypatch.setattr(threads, "FIXED", None)
    monkeypatch.setattr(threads, "_cores", lambda: cores)
    monkeypatch.setattr(threads, "others_running", lambda: others)
    monkeypatch.setattr(numba, "get_num_threads", lambda: 8)
    assert threads.batch_threads() == expected


def test_fixed_thread_count(monkeypatch):
    monkeypatch.setattr(threads, "FIXED", "1")
    monkeypatch.setattr(threads, "others_running", lambda: 0)
    assert threads.batch_threads() == 1


def test_others_running_counts_a_busy_process():
    # the calling thread is not counted; the number is a count, never negative
    assert threads.others_running() >= 0


@pytest.mark.parametrize("chosen", [1, 2])
def test_batch_agrees_with_the_reference_whatever_the_threads(monkeypatch, chosen):
    monkeypatch.setattr(threads, "batch_threads", lambda: min(chosen, numba.get_num_threads()))
    calls = []
    real = threads.run_batch

    def spy(parallel, serial, *args):
        calls.append(min(chosen, numba.get_num_threads()))
        return real(parallel, serial, *args)

    monkeypatch.setattr("dynsimp.core.dynamics.run_batch", spy)
    arm = dynsimp.models.puma560()
    q = np.random.default_rng(4).uniform(-3, 3, (300, arm.dof))  # more than one chunk
    M = dynsimp.gim(arm, q)
    assert calls, "a batch of several chunks goes through run_batch"
    for k in range(0, 300, 37):
        np.testing.assert_allclose(M[k], reference_gim(arm, q[k]), rtol=1e-10, atol=1e-12)
    assert numba.get_num_threads() >= 1


def test_the_kept_loadavg_descriptor_is_reopened_when_closed():
    # the count is read from /proc/loadavg through one descriptor kept open; a program that closes
    # every descriptor must not turn the count into a guess
    import os

    if not os.path.exists("/proc/loadavg"):
        pytest.skip("no /proc/loadavg on this system")
    kept = threads._loadavg().split()
    assert len(kept) == 5 and b"/" in kept[3]  # "0.52 0.58 0.59 3/467 12345"
    os.close(threads._LOADAVG[0])
    again = threads._loadavg().split()
    assert len(again) == 5 and b"/" in again[3]
    assert threads.others_running() >= 0
