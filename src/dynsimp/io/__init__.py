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
    kind = _xml_format(path) if suffix in (*URDF_SUFFIXES, ".mjcf") else None
    if kind == "mjcf":  # MuJoCo's format, whatever the suffix says
        from .mjcf import load_mjcf

        return load_mjcf(path)
    if kind == "urdf":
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
    """Write a robot as URDF (``.urdf``), model file (``.yaml``) or MJCF (``.mjcf``; ``.xml`` too
    for an arm read from MJCF, written back into its document), by the file's suffix.

    An existing file is kept unless ``overwrite=True``; the file is written atomically and a
    symbolic link at ``path`` is refused (:func:`dynsimp.io.outputs.write_output`).
    """
    from .outputs import write_output

    content = design_content(robot, path)
    if Path(path).exists() and not overwrite:  # said for Python callers (the CLI checked --out before)
        raise FileExistsError(f"{path} exists; pass overwrite=True (CLI: --force) to replace it")
    write_output(path, content, force=overwrite)


def design_content(robot: Robot, path: str | Path):
    """What :func:`save` writes to ``path`` (by its suffix), for
    :func:`dynsimp.io.outputs.write_outputs`: the text, or for a design written back into its
    MJCF document a function that writes it at the (temporary) path it is given.

    Example:
        >>> import dynsimp
        >>> design_content(dynsimp.models.planar2r(), "arm.yaml").startswith("# dynsimp model file")
        True
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".xml", ".mjcf") and getattr(robot.source, "format", None) == "mjcf":  # back into its MJCF
        from .mjcf import save_mjcf

        def write_mjcf(temporary: Path) -> None:
            try:
                save_mjcf(robot, temporary)
            except ValueError as exc:  # name the file asked for, not the temporary one
                raise ValueError(str(exc).replace(str(temporary), str(path))) from None

        return write_mjcf
    if suffix == ".mjcf":  # a new MJCF document (serial arms): springs as spatial tendons
        from .mjcf import to_mjcf

        return to_mjcf(robot)
    if suffix in URDF_SUFFIXES:
        from .urdf import to_urdf

        return to_urdf(robot)
    if suffix in MODEL_SUFFIXES and not isinstance(robot, Robot):  # a closed-loop arm
        from .modelfile import to_loop_model_text

        return to_loop_model_text(robot)
    if suffix in MODEL_SUFFIXES:
        from .modelfile import to_model_text

        return to_model_text(robot)
    raise ValueError(f"{path}: unknown file type {suffix!r}; use .urdf, .yaml or .mjcf")


def _xml_format(path: Path) -> str:
    """``"mjcf"`` or ``"urdf"``, from the root element of an XML file (``<mujoco>`` or ``<robot>``),
    not from its suffix or words in its comments."""
    from .strict import decode_xml, read_bytes, root_element

    root = root_element(decode_xml(read_bytes(path), file=str(path)), file=str(path))
    if root == "mujoco":
        return "mjcf"
    if root == "robot":
        return "urdf"
    raise ModelError(f"neither URDF nor MJCF: the root element is <{root}>, not <robot> or <mujoco>", file=str(path))
