"""Run the ``dynsimp`` CLI in a child process with bounded memory and time, for hostile input
(alias bombs, huge files) that must fail fast and cleanly rather than exhaust the machine."""

from __future__ import annotations

import subprocess
import sys

#: Address-space limit of the child (bytes): dynsimp with NumPy, SciPy and Numba loaded needs
#: a few hundred MiB; an alias bomb grew past 2 GiB before it failed.
MEMORY_LIMIT = 2**30

_CHILD = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
from dynsimp.cli import main
sys.argv = ["dynsimp", *sys.argv[1:]]
main()
"""


def run_limited(*args: str, timeout: float = 60.0, limit: int = MEMORY_LIMIT) -> subprocess.CompletedProcess:
    """``dynsimp ARGS`` in a child limited to ``limit`` bytes of address space and ``timeout`` s."""
    code = _CHILD.format(limit=limit)
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=timeout)
