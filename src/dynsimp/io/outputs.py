"""Output paths checked before any work starts, so a long computation never ends in a failed write.

Example:
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> check_output(folder / "new" / "arm.urdf", force=False) == folder / "new" / "arm.urdf"
    True
    >>> check_output(folder, force=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dynsimp.model.ModelError: ...: --out: is an existing directory; give a file name
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

from ..model import ModelError

#: Virtual file systems: writing there does not make a file (or does harm).
_VIRTUAL = (Path("/proc"), Path("/sys"), Path("/dev"))


def check_output(path: str | Path, *, force: bool, suffixes: tuple[str, ...] | None = None) -> Path:
    """The path ``--out`` names, if a file can be written there; ``ModelError`` otherwise.

    Refused: an existing directory, an existing file without ``force``, a place under ``/proc``,
    ``/sys`` or ``/dev``, a parent that is a file or is not writable, a suffix not in ``suffixes``.
    Missing parent directories are fine (they are created when the file is written).
    """
    name = str(path)
    where = {"file": name, "field": "--out"}
    try:
        target = Path(path)
        resolved = target.resolve()
        if any(resolved == v or v in resolved.parents for v in _VIRTUAL):
            raise ModelError("is on a virtual file system; choose an ordinary file", **where)
        if suffixes is not None and target.suffix.lower() not in suffixes:
            raise ModelError(f"unknown file type {target.suffix!r}; use one of {', '.join(suffixes)}", **where)
        if target.is_dir():
            raise ModelError("is an existing directory; give a file name", **where)
        if target.exists() or target.is_symlink():
            if not force:
                raise ModelError("exists; add --force to overwrite it", **where)
            if not os.access(target, os.W_OK):
                raise ModelError("exists and cannot be written (no permission)", **where)
            return target
        parent = resolved.parent
        while not parent.exists():  # the nearest existing ancestor must be a writable directory
            parent = parent.parent
        if not parent.is_dir():
            raise ModelError(f"{parent} is a file, not a directory", **where)
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ModelError(f"cannot write in {parent} (no permission)", **where)
    except OSError as exc:
        raise ModelError(f"cannot be written: {exc.strerror or exc}", **where) from None
    except ValueError as exc:
        if isinstance(exc, ModelError):
            raise
        raise ModelError(f"cannot be written: {exc}", **where) from None
    return target


class NonFiniteOutput(RuntimeError):
    """A result holds NaN or an infinity: not standard JSON, and a sign of a bug (exit 1)."""


def print_json(data: Any) -> None:
    """One standard JSON object on stdout (NaN and infinities are refused, not printed).

    Example:
        >>> print_json({"dof": 2})
        {
          "dof": 2
        }
        >>> print_json({"x": float("nan")})
        Traceback (most recent call last):
        ...
        dynsimp.io.outputs.NonFiniteOutput: the result holds NaN or an infinity, which JSON cannot carry
    """
    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except ValueError:
        raise NonFiniteOutput("the result holds NaN or an infinity, which JSON cannot carry") from None
    sys.stdout.write(text + "\n")
