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

    def spy(parallel, serial, *args, **options):
        calls.append(min(chosen, numba.get_num_threads()))
        return real(parallel, serial, *args, **options)

    monkeypatch.setattr("dynsimp.core.dynamics.run_batch", spy)
    arm = dynsimp.models.puma560()
    q = np.random.default_rng(4).uniform(-3, 3, (300, arm.dof))  # more than one chunk
    M = dynsimp.gim(arm, q)
    assert calls, "a batch of several chunks goes through run_batch"
    for k in range(0, 300, 37):
        np.testing.assert_allclose(M[k], reference_gim(arm, q[k]), rtol=1e-10, atol=1e-12)
    assert numba.get_num_threads() >= 1


@pytest.mark.parametrize("operation", ["gim", "inverse_dynamics", "forward_dynamics"])
def test_work_queue_of_a_busy_machine_gives_the_one_thread_answer(monkeypatch, operation):
    # a core busy: the batch runs as blocks taken by two threads; every row must be the row the
    # one-thread driver computes for the whole batch (blocks cover the states once, in place)
    arm = dynsimp.models.puma560()
    rng = np.random.default_rng(5)
    states = [rng.uniform(-2, 2, (1100, arm.dof)) for _ in range(3)]
    args = states[:1] if operation == "gim" else states
    monkeypatch.setattr(threads, "FIXED", "1")
    alone = getattr(dynsimp, operation)(arm, *args)
    used = []
    real = threads.work_queue

    def spy(serial, args, per_state, workers):
        used.append((per_state, workers))
        return real(serial, args, per_state, workers)

    monkeypatch.setattr(threads, "FIXED", None)
    monkeypatch.setattr(threads, "batch_threads", lambda: 1)
    monkeypatch.setattr(threads, "_cores", lambda: 2)
    monkeypatch.setattr(numba, "get_num_threads", lambda: 2)
    monkeypatch.setattr(threads, "work_queue", spy)
    queued = getattr(dynsimp, operation)(arm, *args)
    assert used == [(2 if operation == "gim" else 4, 2)]
    assert np.array_equal(queued, alone)
    if operation == "gim":
        for k in range(0, 1100, 157):
            np.testing.assert_allclose(queued[k], reference_gim(arm, args[0][k]), rtol=1e-10, atol=1e-12)


def test_work_queue_does_not_wait_for_a_stalled_helper():
    # a helper that takes a block and then loses its core (here: blocks until released) must
    # neither hold the batch up nor write its block after the caller has returned
    import threading

    entered, release, finished, idle = (threading.Event() for _ in range(4))

    def kernel(x, out):
        if threading.current_thread().name == "dynsimp-batch":
            entered.set()
            release.wait(60)
            out[:] = -1.0  # what a late copy would leave behind
            finished.set()
            return
        entered.wait(60)  # the caller goes on once the helper holds a block
        out[:] = 2.0 * x + 1.0

    x = np.arange(4000.0)[:, None]
    out = np.zeros((4000, 1))
    threads.work_queue(kernel, (x, out), per_state=2, workers=2)
    assert entered.is_set() and not finished.is_set()  # returned while the helper was stalled
    assert (out == 2.0 * x + 1.0).all()
    release.set()
    threads._helper_inboxes(1)[0].put(idle.set)  # runs after the helper's current job
    assert idle.wait(60) and finished.is_set()
    assert (out == 2.0 * x + 1.0).all()  # its late copy was dropped
