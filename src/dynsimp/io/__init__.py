"""Model input and output: URDF and the dynsimp model file (YAML).

Example:
    >>> import tempfile, pathlib, dynsimp
    >>> arm = dynsimp.models.planar2r()
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "arm.yaml"
    >>> dynsimp.save(arm, path)
    >>> dynsimp.load(path) == arm
    True
"""

from __future__ import annotations

import warnings
from pathlib import Path

from ..model import ModelError, Robot

URDF_SUFFIXES = (".urdf", ".xml")
MODEL_SUFFIXES = (".yaml", ".yml")


def load(path: str | Path, tip: str | None = None) -> Robot:
    """Read a robot from a ``.urdf`` file or a dynsimp model file (``.yaml``/``.yml``).

    ``tip`` picks the chain from the root to that link when a URDF is a tree.
    A name of a built-in model (see :func:`dynsimp.models.names`) is accepted too.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        exists = path.exists()
    except (OSError, ValueError) as exc:  # a name too long, an embedded NUL...
        raise ModelError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", file=str(path)) from None
    if not exists:
        from . import builtin

        if not suffix and str(path) in builtin.names() + builtin.loop_names():
            return builtin.get(str(path))
        raise ModelError("no such file (nor a built-in model name)", file=str(path))
    if suffix == ".mjcf" or (suffix == ".xml" and _is_mjcf(path)):  # MuJoCo's format
        from .mjcf import load_mjcf

        return load_mjcf(path)
    if suffix in URDF_SUFFIXES:
        from .urdf import load_urdf

        return _warn_inertia_free(load_urdf(path, tip=tip), path)
    if suffix in MODEL_SUFFIXES:
        from .modelfile import load_model

        if tip is not None:
            raise ModelError(
                "--tip applies to URDF trees; a model file is already a chain", file=str(path), field="tip"
            )
        return _warn_inertia_free(load_model(path), path)
    raise ModelError(f"unknown file type {suffix!r}: use .urdf or .yaml", file=str(path))


def _warn_inertia_free(robot: Robot, path: Path) -> Robot:
    """Say at load time what forward dynamics will refuse: a joint that never carries inertia."""
    from ..model import ModelWarning, inertia_free_joint

    if not isinstance(robot, Robot):  # a closed-loop arm: its reduced GIM is checked by its own layer
        return robot
    joint = inertia_free_joint(robot)
    if joint is not None:
        message = "can never carry inertia about its axis (nothing off the axis beyond it, no armature)"
        warnings.warn(f"{path}: joint {joint}: {message}; forward dynamics are undetermined", ModelWarning, 3)
    return robot


def save(robot: Robot, path: str | Path, *, overwrite: bool = False) -> None:
    """Write a robot as URDF (``.urdf``) or model file (``.yaml``), by the file's suffix.

    An existing file is kept unless ``overwrite=True``.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True (CLI: --force) to replace it")
    suffix = path.suffix.lower()
    if suffix in (".xml", ".mjcf") and getattr(robot.source, "format", None) == "mjcf":  # back into its MJCF
        from .mjcf import save_mjcf

        save_mjcf(robot, path)
    elif suffix in URDF_SUFFIXES:
        from .urdf import save_urdf

        save_urdf(robot, path)
    elif suffix in MODEL_SUFFIXES and not isinstance(robot, Robot):  # a closed-loop arm
        from .modelfile import save_loop_model

        save_loop_model(robot, path)
    elif suffix in MODEL_SUFFIXES:
        from .modelfile import save_model

        save_model(robot, path)
    else:
        raise ValueError(f"{path}: unknown file type {suffix!r}; use .urdf or .yaml")


def _is_mjcf(path: Path) -> bool:
    """Whether an ``.xml`` file is MJCF (root element ``<mujoco>``) rather than URDF."""
    from .strict import decode_xml

    try:  # the first 4 KiB only, decoded as the file declares (a UTF-16 MJCF is MJCF too)
        with open(path, "rb") as handle:
            data = handle.read(4096)
    except OSError:
        return False
    try:
        head = decode_xml(data, file=str(path))
    except ModelError:  # cut inside a character, or an undecodable head: the reader will say
        head = data.decode("utf-8", errors="replace")
    return "<mujoco" in head and "<robot" not in head
