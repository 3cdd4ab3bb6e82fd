"""How many threads a batch runs on: the cores nobody else is using, at the moment it starts.

Numba's thread pool has one thread per core. On a machine where another process keeps a core
busy, a batch split over every core waits at its end for the thread that shares the busy core
(the operating system gives that thread about half of it): two threads on a 2-core machine with
one core busy took twice as long as one thread. :func:`batch_threads` therefore asks, per batch,
how many tasks the kernel is running (the fourth field of ``/proc/loadavg``, this thread included;
the one-minute load average where there is no ``/proc``), and uses the cores left over, at least
one and at most the threads numba was given (``numba.set_num_threads``, ``NUMBA_NUM_THREADS``).

The OpenMP layer's threads normally spin for a while after each parallel region; a spinning
thread would be counted as busy by the next batch, and it takes a core from everyone else.
``OMP_WAIT_POLICY=passive`` (set here unless the user set it, before the OpenMP runtime is
loaded by the first parallel batch) makes them sleep at once.

Example:
    >>> 1 <= batch_threads() <= numba.config.NUMBA_NUM_THREADS
    True
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numba

os.environ.setdefault("OMP_WAIT_POLICY", "passive")
os.environ.setdefault("KMP_BLOCKTIME", "0")  # the same for Intel's OpenMP runtime

#: Set ``DYNSIMP_THREADS`` to a number to switch the choice off and use that many threads.
FIXED = os.environ.get("DYNSIMP_THREADS")


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


_LOADAVG: list[int] = []  # /proc/loadavg, opened once: a read at offset 0 regenerates it


def _loadavg() -> bytes:
    """The text of /proc/loadavg now. Kept open and read with ``pread``: 5 us a batch instead of
    the 30 us of opening it each time (a few percent of a 10,000-state batch on one thread)."""
    if not _LOADAVG:
        _LOADAVG.append(os.open("/proc/loadavg", os.O_RDONLY))
    try:
        return os.pread(_LOADAVG[0], 128, 0)
    except OSError:  # the descriptor was closed under us (a program closing them all): reopen it
        _LOADAVG[0] = os.open("/proc/loadavg", os.O_RDONLY)
        return os.pread(_LOADAVG[0], 128, 0)


def others_running() -> int:
    """Tasks running or runnable now besides the calling thread."""
    try:
        # "0.52 0.58 0.59 3/467 12345": the fourth field counts the runnable tasks now (a short
        # file; /proc/stat's procs_running says the same after a long interrupt line)
        return max(int(_loadavg().split()[3].split(b"/")[0]) - 1, 0)
    except (OSError, ValueError, IndexError, AttributeError):  # no /proc, or no os.pread (Windows)
        pass
    try:
        return max(round(os.getloadavg()[0]) - 1, 0)
    except OSError:
        return 0


def batch_threads() -> int:
    """Threads for the next batch: the free cores, between 1 and numba's thread count."""
    allowed = numba.get_num_threads()
    if FIXED is not None:
        return max(1, min(int(FIXED), allowed))
    return max(1, min(allowed, _cores() - others_running()))


def run_batch(parallel: Callable, serial: Callable, *args) -> None:
    """Run a chunk driver on :func:`batch_threads` threads (``serial``, its twin on the calling
    thread, when that is one), restoring numba's thread count afterwards."""
    allowed = numba.get_num_threads()
    threads = batch_threads()
    if threads == 1:
        serial(*args)
        return
    if threads == allowed:
        parallel(*args)
        return
    numba.set_num_threads(threads)
    try:
        parallel(*args)
    finally:
        numba.set_num_threads(allowed)
