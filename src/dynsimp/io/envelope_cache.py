"""The envelopes of collision meshes kept on disk between runs (issue 20).

Reading a link's meshes and bounding them (:mod:`dynsimp.io.geometry`: the convex hull, the
minimum-volume ellipsoid, the oriented box) takes from a tenth of a second to one second per
link, and every run on the same arm would do it again. Each result is stored as a small JSON
file named by the hash of everything it is computed from: the shapes' tags and attributes, their
placements in the link frame (exact bytes), every mesh file's **contents** (its bytes, hashed:
a mesh rewritten, or a URDF pointing elsewhere, gives another name), and :data:`FORMAT` with the
package version (a change of the computation gives other names too). A stored file that cannot
be read or does not hold a valid envelope is ignored and computed again; a failed write is
ignored (the cache only saves time).

The folder is ``$DYNSIMP_CACHE_DIR/envelopes`` when that variable is set (empty or ``off``:
no cache on disk), else ``$XDG_CACHE_HOME/dynsimp/envelopes``, else
``~/.cache/dynsimp/envelopes``. Deleting it is always safe.

Example:
    >>> import pathlib, tempfile
    >>> from dynsimp.model import Envelope, Origin
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> env = Envelope("ellipsoid", (0.1, 0.2, 0.3), Origin((0.0, 0.0, 0.1)))
    >>> store(b"key", env, folder=folder); load(b"key", folder=folder) == env, load(b"other", folder=folder)
    (True, None)
    >>> import shutil; shutil.rmtree(folder)
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path

from .._version import __version__
from ..model import Envelope, ModelError, Origin

__all__ = ["FORMAT", "cache_dir", "load", "store"]

#: Changes whenever the envelope computation does (with the package version, part of every name).
FORMAT = 1


def cache_dir() -> Path | None:
    """The folder of the stored envelopes, or ``None`` when caching on disk is off.

    Example:
        >>> cache_dir() is None or cache_dir().name == "envelopes"
        True
    """
    given = os.environ.get("DYNSIMP_CACHE_DIR")
    if given is not None:
        return None if given.strip().lower() in ("", "off") else Path(given) / "envelopes"
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(home) / "dynsimp" / "envelopes"


def _path(key: bytes, folder: Path | None) -> Path | None:
    folder = cache_dir() if folder is None else folder
    if folder is None:
        return None
    import hashlib

    name = hashlib.blake2b(key + f"|{FORMAT}|{__version__}".encode(), digest_size=20).hexdigest()
    return folder / f"{name}.json"


def load(key: bytes, folder: Path | None = None) -> Envelope | None:
    """The envelope stored under ``key`` (in ``folder``, default :func:`cache_dir`), or ``None``
    (none stored, caching off, unreadable)."""
    path = _path(key, folder)
    if path is None:
        return None
    try:
        data = json.loads(path.read_text())
        box = data["box"]
        return Envelope(
            data["kind"], tuple(float(v) for v in data["size"]), _origin(data["origin"]),
            None if box is None else (_origin(box["origin"]), tuple(float(v) for v in box["size"])),
        )  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError, ModelError):
        return None  # not there, or not ours: computed again


def store(key: bytes, envelope: Envelope, folder: Path | None = None) -> None:
    """Keep ``envelope`` under ``key`` (in ``folder``, default :func:`cache_dir`; written
    atomically; nothing happens when that fails)."""
    path = _path(key, folder)
    if path is None:
        return
    from .outputs import write_output

    data = {
        "kind": envelope.kind,
        "size": list(envelope.size),
        "origin": {"xyz": list(envelope.origin.xyz), "rpy": list(envelope.origin.rpy)},
        "box": None if envelope.box is None else {
            "origin": {"xyz": list(envelope.box[0].xyz), "rpy": list(envelope.box[0].rpy)},
            "size": list(envelope.box[1]),
        },
    }  # fmt: skip
    with contextlib.suppress(OSError, ModelError):  # floats as JSON keep every bit (repr round trip)
        write_output(path, json.dumps(data) + "\n", force=True)


def _origin(data: dict) -> Origin:
    xyz, rpy = (tuple(float(v) for v in data[key]) for key in ("xyz", "rpy"))
    if len(xyz) != 3 or len(rpy) != 3:
        raise ValueError("an origin has 3 numbers per part")
    return Origin(xyz, rpy)
