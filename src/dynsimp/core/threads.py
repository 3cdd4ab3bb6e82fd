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

When some core is busy, Numba's pool is no help: its threading layers split a loop statically,
one equal share per thread, so the batch ends when the thread that shares a busy core finishes
its share. :func:`run_batch` then runs the batch as a work queue instead: blocks of states, taken
one at a time by the calling thread and by helper threads (one per further core) as each becomes
free, every block computed by the one-thread driver (compiled ``nogil``, so the threads run at
once). A thread on a free core takes more blocks, one on a busy core fewer; nothing spins (a
helper waits on a queue), and the caller never waits for a helper (see :func:`work_queue`). On
a quiet machine the static split is kept (it has no dispatch cost).

Example:
    >>> 1 <= batch_threads() <= numba.config.NUMBA_NUM_THREADS
    True
"""

from __future__ import annotations

import itertools
import os
import queue
import threading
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


def others_running() -> int:
    """Tasks running or runnable now besides the calling thread."""
    try:
        # "0.52 0.58 0.59 3/467 12345": the fourth field counts the runnable tasks now (a short
        # file; /proc/stat's procs_running says the same after a long interrupt line)
        with open("/proc/loadavg", "rb") as stat:
            return max(int(stat.read().split()[3].split(b"/")[0]) - 1, 0)
    except (OSError, ValueError, IndexError):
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


#: The work queue splits a batch into at most this many blocks (each dispatch from Python costs
#: some microseconds), of at least :data:`MIN_BLOCK` states.
MAX_BLOCKS = 16
MIN_BLOCK = 256

_helpers: list[queue.SimpleQueue] = []
_helpers_lock = threading.Lock()


def _helper(inbox: queue.SimpleQueue) -> None:
    while True:
        inbox.get()()


def _helper_inboxes(count: int) -> list[queue.SimpleQueue]:
    """``count`` helper threads (daemons, started on first use), by their inboxes."""
    with _helpers_lock:
        while len(_helpers) < count:
            inbox: queue.SimpleQueue = queue.SimpleQueue()
            threading.Thread(target=_helper, args=(inbox,), daemon=True, name="dynsimp-batch").start()
            _helpers.append(inbox)
        return _helpers[:count]


def work_queue(serial: Callable, args: tuple, per_state: int, workers: int) -> None:
    """Run ``serial(*args)`` as blocks of states taken from a queue by ``workers`` threads (the
    calling one included). The last ``per_state`` arguments hold one row per state, the very last
    the output (the only one ``serial`` writes): each block passes their rows ``a:b``, the other
    arguments whole.

    The caller never waits for a helper: on a loaded machine a helper may take a block and then
    lose its core for longer than the whole batch takes. A helper computes its block into a
    buffer of its own and copies it in only if the block is not done yet; the caller, once no
    block is left to take, computes the blocks still under way itself the same way and returns.
    Both computations of a block are the same kernel on the same rows, so whichever is copied
    in, the output is the one-thread answer; a helper that finishes later finds its block done
    and drops its copy.

    Example:
        >>> import numpy as np
        >>> def double(scale, x, out):
        ...     out[:] = scale * x
        >>> x, out = np.arange(1000.0)[:, None], np.empty((1000, 1))
        >>> work_queue(double, (2.0, x, out), per_state=2, workers=2)
        >>> bool((out == 2 * x).all())
        True
    """
    import numpy as np

    whole, inputs = args[: len(args) - per_state], args[len(args) - per_state : -1]
    out = args[-1]
    count = out.shape[0]
    blocks = max(1, min(MAX_BLOCKS, count // MIN_BLOCK))
    size = -(-count // blocks)
    taken = itertools.count()  # next() is one C call: atomic under the GIL
    done = [False] * blocks
    lock = threading.Lock()

    def computed(block: int) -> tuple[slice, np.ndarray]:
        rows = slice(block * size, min(count, (block + 1) * size))
        private = np.empty_like(out[rows])
        serial(*whole, *(x[rows] for x in inputs), private)
        return rows, private

    def copied(block: int, rows: slice, private: np.ndarray) -> None:
        with lock:
            if not done[block]:
                out[rows] = private
                done[block] = True

    def helper_work() -> None:
        for block in taken:
            if block >= blocks:
                return
            try:
                rows, private = computed(block)
            except BaseException:  # the caller computes the block again, and raises
                return
            copied(block, rows, private)

    for inbox in _helper_inboxes(min(workers, blocks) - 1):
        inbox.put(helper_work)
    for block in taken:  # the caller's own blocks, in place: nobody else writes their rows
        if block >= blocks:
            break
        rows = slice(block * size, min(count, (block + 1) * size))
        serial(*whole, *(x[rows] for x in inputs), out[rows])
        with lock:
            done[block] = True
    with lock:
        pending = [block for block in range(blocks) if not done[block]]
    for block in pending:  # taken by a helper that has not finished it: do not wait
        copied(block, *computed(block))


def run_batch(parallel: Callable, serial: Callable, *args, per_state: int = 0) -> None:
    """Run a chunk driver on :func:`batch_threads` threads (``serial``, its twin on the calling
    thread, when that is one), restoring numba's thread count afterwards. With ``per_state``
    (the last that many arguments hold one row per state) and a core busy, the batch runs as a
    :func:`work_queue` over every core instead (see the module docstring)."""
    allowed = numba.get_num_threads()
    threads = batch_threads()
    if threads == allowed:
        (parallel if allowed > 1 else serial)(*args)
        return
    workers = min(allowed, _cores())
    if per_state and FIXED is None and workers > 1 and args[-1].shape[0] >= 2 * MIN_BLOCK:
        work_queue(serial, args, per_state, workers)
        return
    if threads == 1:
        serial(*args)
        return
    numba.set_num_threads(threads)
    try:
        parallel(*args)
    finally:
        numba.set_num_threads(allowed)
