"""Keep solver chatter off stdout: a ``--json`` answer must be the only thing printed there.

Solvers and their C libraries print on file descriptor 1 directly (SCS prints ``ERROR: could not
determine problem status.`` from C), below Python's ``sys.stdout``; :func:`captured_stdout`
points descriptor 1 at a temporary file for the duration and hands what was printed to the
``dynsimp.solver`` logger (level INFO), so it is kept for whoever configures logging.

Example:
    >>> with captured_stdout() as said:
    ...     print("chatter")
    >>> said
    ['chatter']
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import logging
import os
import sys
import tempfile
from collections.abc import Iterator

log = logging.getLogger("dynsimp.solver")


def _flush_c_stdio() -> None:
    """Flush C's stdio buffers, so that text a library printf-ed lands where fd 1 points now."""
    with contextlib.suppress(OSError, AttributeError):  # no C runtime to talk to: nothing to flush
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def captured_stdout() -> Iterator[list[str]]:
    """Redirect file descriptor 1 (and ``sys.stdout``) into a temporary file; on exit the list
    yielded holds the lines printed, which also go to the ``dynsimp.solver`` logger."""
    lines: list[str] = []
    python_text = io.StringIO()  # what Python code prints (sys.stdout need not be fd 1)
    sys.stdout.flush()
    _flush_c_stdio()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        try:
            with contextlib.redirect_stdout(python_text):
                yield lines
        finally:
            sys.stdout.flush()
            _flush_c_stdio()
            os.dup2(saved, 1)
            os.close(saved)
            sink.seek(0)
            text = python_text.getvalue() + sink.read().decode("utf-8", errors="replace")
            lines.extend(line for line in text.splitlines() if line.strip())
            for line in lines:
                log.info("%s", line)
