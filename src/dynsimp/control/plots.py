"""Figures of closed-loop runs: tracking error and joint torque over time, one panel per joint,
one line per arm (the original and the simplified design on the same reference).

Example:
    >>> import dynsimp, tempfile, pathlib
    >>> from dynsimp.control import make_controller, default_motion, simulate
    >>> arm = dynsimp.models.planar2r()
    >>> run = simulate(arm, make_controller("pd", arm), default_motion(arm, 0.2))
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> sorted(p.name for p in save_figures([("planar2r", run)], out))
    ['torque.png', 'torque.svg', 'tracking_error.png', 'tracking_error.svg']
"""

from __future__ import annotations

from pathlib import Path

from .simulate import SimulationResult
from .trajectory import actuated_joints

FIGURES = ("tracking_error", "torque")


def figure_paths(out: Path) -> list[Path]:
    """The files :func:`save_figures` writes into ``out``."""
    return [Path(out) / f"{name}.{ext}" for name in FIGURES for ext in ("png", "svg")]


def render(fig, ext: str) -> bytes:
    """A figure as ``ext`` (``png``, ``svg``) bytes, reproducibly: the same run gives the same
    bytes (no date, fixed SVG ids)."""
    import matplotlib

    from ..io.outputs import figure_bytes

    with matplotlib.rc_context({"svg.hashsalt": "dynsimp"}):
        return figure_bytes(fig, format=ext, dpi=110, metadata={"Date": None} if ext == "svg" else None)


def save(fig, path: Path) -> None:
    """Write one figure (format by the suffix), reproducibly and atomically, replacing a file there."""
    from ..io.outputs import write_output

    write_output(path, render(fig, Path(path).suffix.lstrip(".").lower()), force=True)


def save_figures(
    runs: list[tuple[str, SimulationResult]], out: Path, formats: tuple[str, ...] = ("png", "svg"), *,
    force: bool = True,
) -> list[Path]:
    """Write ``tracking_error`` and ``torque`` in each of ``formats`` into ``out``, all of them or
    none (:func:`dynsimp.io.outputs.write_outputs`: atomic, symbolic links refused, existing
    files replaced only with ``force``); return the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io.outputs import write_outputs

    out = Path(out)
    first = runs[0][1]
    n = first.robot.dof
    files: dict[Path, bytes] = {}
    for name, label, unit_of in (
        ("tracking_error", "tracking error", lambda j: "rad" if j.is_revolute else "m"),
        ("torque", "torque", lambda j: "N·m" if j.is_revolute else "N"),
    ):
        fig, axes = plt.subplots(n, 1, figsize=(7.0, 1.6 + 1.5 * n), sharex=True, squeeze=False)
        for k, (ax, joint) in enumerate(zip(axes[:, 0], actuated_joints(first.robot), strict=True)):
            for arm, run in runs:
                values = run.error[:, k] if name == "tracking_error" else run.tau[:, k]
                ax.plot(run.t, values, label=arm, linewidth=1.2)
            ax.set_ylabel(f"joint {k + 1} [{unit_of(joint)}]")
            ax.grid(alpha=0.3)
        axes[0, 0].set_title(f"{label}: {first.controller.name}, {first.trajectory.name} reference")
        axes[0, 0].legend(loc="best", fontsize="small")
        axes[-1, 0].set_xlabel("t [s]")
        fig.tight_layout()
        try:
            for ext in formats:
                files[out / f"{name}.{ext}"] = render(fig, ext)
        finally:
            plt.close(fig)
    return write_outputs(files, force=force)
