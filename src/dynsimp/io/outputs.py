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

import contextlib
import errno
import io
import json
import os
import secrets
import stat
import sys
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from ..model import ModelError

#: Virtual file systems: writing there does not make a file (or does harm).
_VIRTUAL = (Path("/proc"), Path("/sys"), Path("/dev"))


def check_output(path: str | Path, *, force: bool, suffixes: tuple[str, ...] | None = None) -> Path:
    """The path ``--out`` names, if a file can be written there; ``ModelError`` otherwise.

    Refused: a symbolic link, an existing directory, an existing file without ``force``, a place under ``/proc``,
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
        if target.is_symlink():  # even with --force: the write would land wherever the link points
            raise ModelError("is a symbolic link; dynsimp does not write through links", **where)
        if target.is_dir():
            raise ModelError("is an existing directory; give a file name", **where)
        if target.exists():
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


# --- atomic, confined writes (issue 19) --------------------------------------------------------
#
# Every file dynsimp writes goes through :func:`write_outputs`: the content is written to a
# temporary file in the target's own folder, flushed to disk, and only then renamed over the
# target, so a full disk, a size limit or a crash leaves the previous file as it was. A set of
# files (the header and sources of ``codegen``, the figures of ``simulate``, a design and its
# torque figure) appears whole or not at all. A target that is a symbolic link is refused (a
# dangling link in the output folder would otherwise carry the write anywhere), and without
# ``force`` an existing file is never replaced: the final step is a hard link, which fails if
# the name exists, so two runs racing for one name cannot both win.

#: What :func:`write_outputs` writes: text (UTF-8), bytes, or a function that writes the file
#: at the (temporary) path it is given, for writers that only know how to write to a path.
Content = str | bytes | Callable[[Path], None]


class OutputExists(ModelError, FileExistsError):
    """An output file exists and replacing it was not asked for (a ``ModelError`` naming the
    file, and a ``FileExistsError``), said as ``<file> exists; ...``."""

    def _text(self) -> str:
        return f"{self.file} {self.message}"


def _refusal(path: Path, message: str) -> ModelError:
    return ModelError(message, file=str(path))


def _exists(path: Path, message: str = "exists; add --force to overwrite it") -> OutputExists:
    return OutputExists(message, file=str(path))


def check_outputs(paths: Iterable[str | Path], *, force: bool) -> list[Path]:
    """The paths, if each may be written: not a symbolic link, not a directory, not an existing
    file unless ``force``. ``ModelError`` naming the first that may not. Nothing is created.

    Example:
        >>> import tempfile, pathlib
        >>> folder = pathlib.Path(tempfile.mkdtemp())
        >>> (folder / "old.h").write_text("keep me")
        7
        >>> check_outputs([folder / "new.h", folder / "old.h"], force=False)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.io.outputs.OutputExists: .../old.h exists; add --force to overwrite it
    """
    out = []
    for path in map(Path, paths):
        try:
            info = os.lstat(path)
        except FileNotFoundError:
            out.append(path)
            continue
        except OSError as exc:
            raise _refusal(path, f"cannot be written: {exc.strerror or exc}") from None
        if stat.S_ISLNK(info.st_mode):
            raise _refusal(path, "is a symbolic link; dynsimp does not write through links (remove it or "
                                 "choose another place)")
        if stat.S_ISDIR(info.st_mode):
            raise _refusal(path, "is an existing directory")
        if not stat.S_ISREG(info.st_mode):
            raise _refusal(path, "exists and is not a regular file")
        if not force:
            raise _exists(path)
        out.append(path)
    return out


def write_output(path: str | Path, content: Content, *, force: bool = False) -> Path:
    """Write one file atomically (see :func:`write_outputs`).

    Example:
        >>> import tempfile, pathlib
        >>> target = pathlib.Path(tempfile.mkdtemp()) / "arm.yaml"
        >>> write_output(target, "name: arm\\n").read_text()
        'name: arm\\n'
    """
    return write_outputs({path: content}, force=force)[0]


def write_outputs(files: Mapping[str | Path, Content], *, force: bool = False) -> list[Path]:
    """Write all of ``files`` (``{path: content}``) or none of them; return the paths.

    Missing folders are created. Each file is written to a temporary file beside its target,
    synced, then renamed over it. Refused with :class:`~dynsimp.model.ModelError` naming the
    file: a target that is a symbolic link or a directory, an existing file without ``force``
    (checked again atomically at the rename, so a file made meanwhile by another run is not
    replaced either), and any failed write (disk full, file too large, no permission). After a
    refusal or a failure the files that were there are unchanged and no temporary file remains.

    Example:
        >>> import tempfile, pathlib
        >>> folder = pathlib.Path(tempfile.mkdtemp())
        >>> [p.name for p in write_outputs({folder / "a.h": "/* a */\\n", folder / "a.c": b"int a;\\n"})]
        ['a.h', 'a.c']
        >>> write_outputs({folder / "b.c": "x", folder / "a.c": "y"})  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.io.outputs.OutputExists: .../a.c exists; add --force to overwrite it
        >>> sorted(p.name for p in folder.iterdir())  # b.c was not written either
        ['a.c', 'a.h']
    """
    targets = check_outputs([Path(p) for p in files], force=force)
    contents = list(files.values())
    if len({os.path.abspath(p) for p in targets}) != len(targets):
        raise ValueError("the same output file is named twice")
    folders: dict[Path, int] = {}
    staged: list[tuple[Path, int, str]] = []  # (target, folder fd, temporary name)
    done: list[tuple[Path, int, str | None, bool]] = []  # (target, fd, backup name, created)
    try:
        for target, content in zip(targets, contents, strict=True):
            parent = target.parent
            if parent not in folders:
                folders[parent] = _open_folder(parent)
            staged.append((target, folders[parent], _stage(target, folders[parent], content)))
        for target, fd, temporary in staged:
            done.append(_commit(target, fd, temporary, force))
        for fd in folders.values():
            _sync_folder(fd)
    except BaseException:
        for target, fd, backup, created in reversed(done):  # roll back what was renamed
            _undo(target, fd, backup, created)
        done = []
        raise
    finally:
        for _, fd, temporary in staged:
            _remove(temporary, fd)
        for _, fd, backup, _ in done:
            if backup is not None:
                _remove(backup, fd)
        for fd in folders.values():
            os.close(fd)
    return targets


def _open_folder(parent: Path) -> int:
    """A descriptor of the target's folder (created if missing): every later step names files
    relative to it, so the writes stay in that folder even if a path component is swapped."""
    try:
        parent.mkdir(parents=True, exist_ok=True)
        return os.open(parent, os.O_RDONLY | os.O_DIRECTORY | getattr(os, "O_CLOEXEC", 0))
    except (FileExistsError, NotADirectoryError):
        raise _refusal(parent, "is not a directory") from None
    except OSError as exc:
        raise _refusal(parent, f"cannot be written in: {exc.strerror or exc}") from None


def _stage(target: Path, fd: int, content: Content) -> str:
    """Write ``content`` to a new temporary file in the folder ``fd``; its name."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        temporary = f".{target.name}.{secrets.token_hex(6)}.tmp"
        try:
            handle = os.open(temporary, flags, 0o666, dir_fd=fd)  # the umask applies, as for any new file
            break
        except FileExistsError:
            continue
        except OSError as exc:
            raise _refusal(target, f"cannot be written: {exc.strerror or exc}") from None
    else:  # pragma: no cover - 100 collisions of 48 random bits
        raise _refusal(target, "cannot be written: no free temporary name")
    try:
        try:
            old = os.stat(target.name, dir_fd=fd, follow_symlinks=False)
            os.fchmod(handle, stat.S_IMODE(old.st_mode))  # a replaced file keeps its permissions
        except FileNotFoundError:
            pass
        if callable(content):
            os.close(handle)
            handle = -1
            content(target.parent / temporary)
            handle = os.open(temporary, os.O_RDWR | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), dir_fd=fd)
        else:
            data = content.encode("utf-8") if isinstance(content, str) else bytes(content)
            view = memoryview(data)
            while view:
                view = view[os.write(handle, view):]
        os.fsync(handle)
    except BaseException as exc:
        if handle >= 0:
            os.close(handle)
            handle = -1
        _remove(temporary, fd)
        if isinstance(exc, OSError) and not isinstance(exc, ModelError):
            raise _refusal(target, f"cannot be written: {exc.strerror or exc}") from None
        raise
    finally:
        if handle >= 0:
            os.close(handle)
    return temporary


def _commit(target: Path, fd: int, temporary: str, force: bool) -> tuple[Path, int, str | None, bool]:
    """Rename the staged file to the target's name: ``(target, fd, backup, created)``. Without
    ``force`` a hard link makes the name (failing if it exists); with it the old file is first
    kept under a backup name, so that a later failure of the set can put it back."""
    name = target.name
    try:
        old = os.stat(name, dir_fd=fd, follow_symlinks=False)
    except FileNotFoundError:
        old = None
    if old is not None and stat.S_ISLNK(old.st_mode):  # made meanwhile
        raise _refusal(target, "is a symbolic link; dynsimp does not write through links")
    if old is not None and not force:
        raise _exists(target)
    try:
        if old is None:
            try:
                os.link(temporary, name, src_dir_fd=fd, dst_dir_fd=fd, follow_symlinks=False)
            except FileExistsError:
                if not force:
                    raise _exists(target, "exists (written meanwhile by another program); add --force to "
                                          "overwrite it") from None
                os.replace(temporary, name, src_dir_fd=fd, dst_dir_fd=fd)
                return target, fd, None, False
            except OSError as exc:
                if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
                    raise
                # no hard links here (some network and FAT file systems): claim the name, then rename
                os.close(os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600, dir_fd=fd))
                os.replace(temporary, name, src_dir_fd=fd, dst_dir_fd=fd)
                return target, fd, None, True
            _remove(temporary, fd)
            return target, fd, None, True
        backup = None
        try:
            backup = f".{name}.{secrets.token_hex(6)}.old"
            os.link(name, backup, src_dir_fd=fd, dst_dir_fd=fd, follow_symlinks=False)
        except OSError:
            backup = None  # no hard links: the old file cannot be restored if a later file fails
        try:
            os.replace(temporary, name, src_dir_fd=fd, dst_dir_fd=fd)
        except BaseException:
            if backup is not None:  # the old file is still in place: its second name goes
                _remove(backup, fd)
            raise
        return target, fd, backup, False
    except ModelError:
        raise
    except FileExistsError:
        raise _exists(target) from None
    except OSError as exc:
        raise _refusal(target, f"cannot be written: {exc.strerror or exc}") from None


def _undo(target: Path, fd: int, backup: str | None, created: bool) -> None:
    try:
        if backup is not None:
            os.replace(backup, target.name, src_dir_fd=fd, dst_dir_fd=fd)
        elif created:
            os.unlink(target.name, dir_fd=fd)
    except OSError:
        pass


def _remove(name: str, fd: int) -> None:
    with contextlib.suppress(OSError):
        os.unlink(name, dir_fd=fd)


def _sync_folder(fd: int) -> None:
    with contextlib.suppress(OSError):  # the renames themselves reach the disk
        os.fsync(fd)


def figure_bytes(figure, **savefig) -> bytes:
    """A Matplotlib figure rendered in memory (``savefig`` keywords, ``format`` included), for
    :func:`write_outputs`.

    Example:
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import matplotlib.pyplot as plt
        >>> figure_bytes(plt.figure(figsize=(1, 1)), format="png")[:4]
        b'\\x89PNG'
    """
    buffer = io.BytesIO()
    figure.savefig(buffer, **savefig)
    return buffer.getvalue()
