"""Figures of the report as inline SVG (Matplotlib): the arm at a configuration, element sweeps.

The arm drawing follows the placements of :mod:`dynsimp.model`: ``pose_k = pose_{k-1} · pre_k ·
motion_k(q_k) · post_k``, link ``k``'s data in ``pose_k``. It shows each link as the polyline
through its frame origins, each joint axis as a short segment through the joint, each mass
centre as a dot, and each link's *inertia ellipsoid*: the uniform solid ellipsoid with the link's
mass and central inertia (semi-axes ``a_i = sqrt(5 (I_j + I_k - I_i) / (2 m))`` along the
principal axes), and a link's envelope when the model gives one.

Example:
    >>> from dynsimp import models
    >>> svg = arm_svg(models.planar2r())
    >>> svg.startswith("<svg") and svg.rstrip().endswith("</svg>")
    True
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence

import numpy as np

from ..model import Robot, homogeneous

__all__ = ["arm_frames", "arm_svg", "drawn_envelopes", "inertia_ellipsoid", "svg_of", "sweep_svg", "sweeps_svg",
           "targeted_svg", "torques_svg"]

#: One colour per meaning in every figure of the report (the page's legend names them:
#: :data:`LEGEND`): the original arm and the design. Joints are never told apart by colour but
#: by panel or line style (:data:`STYLES`).
ORIGINAL, DESIGN = "#1f5fa8", "#d9480f"
BEFORE, AFTER = ORIGINAL, DESIGN  # the names the drawings use
#: An effort limit (torque figures) and a tolerance (verification figure).
LIMIT = "#862e9c"
#: Line styles of the configurations the other joints are held at in a sweep: the zero
#: configuration, then sampled states (Matplotlib names, and the SVG dash patterns of the legend).
STYLES = ("-", "--", ":", "-.")


_DECIMALS = re.compile(r"(\d\.\d\d)\d+")


def svg_of(figure) -> str:
    """A Matplotlib figure as an ``<svg>`` element to inline in HTML (text as paths, no fonts)."""
    import matplotlib

    buffer = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "path"}):
        # fixed margins set by each figure: a "tight" box would lay the figure out twice
        figure.savefig(buffer, format="svg")
    text = buffer.getvalue()
    text = re.sub(r"<metadata>.*?</metadata>", "", text, flags=re.S)  # RDF boilerplate
    # path coordinates to 0.01 pt (Matplotlib writes 6 decimals): a page of many sweeps is half the size
    text = re.sub(r' d="[^"]*"', lambda m: _DECIMALS.sub(r"\1", m.group(0)), text)
    return text[text.index("<svg") :]


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis / np.linalg.norm(axis)
    c, s, v = np.cos(angle), np.sin(angle), 1.0 - np.cos(angle)
    return np.array(
        [
            [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
        ]
    )


def arm_frames(robot: Robot, q: Sequence[float] | None = None):
    """Per joint ``(joint_point, axis_direction, link_pose)`` in the world frame at ``q``
    (zeros by default), plus the base pose.

    Example:
        >>> from dynsimp import models
        >>> base, frames = arm_frames(models.planar2r())
        >>> [round(float(f[2][0, 3]), 3) for f in frames]  # a1 = 0.5, a2 = 0.4: x of each link frame at q = 0
        [0.5, 0.9]
    """
    q = np.zeros(robot.dof) if q is None else np.asarray(q, dtype=float)
    pose = robot.base.matrix
    base = pose
    frames = []
    for (pre, axis, post), joint, qk in zip(robot.placements, robot.joints, q, strict=True):
        at_joint = pose @ pre
        direction = at_joint[:3, :3] @ axis
        if joint.is_revolute:
            motion = homogeneous(_rotation(axis, qk), (0.0, 0.0, 0.0))
        else:
            motion = homogeneous(np.eye(3), axis * qk)
        pose = at_joint @ motion @ post
        frames.append((at_joint[:3, 3].copy(), direction / np.linalg.norm(direction), pose))
    return base, frames


def inertia_ellipsoid(mass: float, inertia_tensor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Semi-axes and principal directions (columns) of the uniform solid ellipsoid with this
    mass and central inertia; zeros for a massless link.

    Example:
        >>> import numpy as np
        >>> m, a, b, c = 2.0, 0.3, 0.2, 0.1   # a solid ellipsoid's inertia is m (b² + c²) / 5 ...
        >>> I = np.diag([m * (b*b + c*c), m * (a*a + c*c), m * (a*a + b*b)]) / 5
        >>> np.round(inertia_ellipsoid(m, I)[0], 6).tolist()
        [0.3, 0.2, 0.1]
    """
    if mass <= 0:
        return np.zeros(3), np.eye(3)
    moments, axes = np.linalg.eigh(inertia_tensor)
    total = moments.sum()
    squares = 5.0 * (total - 2.0 * moments) / (2.0 * mass)
    return np.sqrt(np.clip(squares, 0.0, None)), axes


def _ellipse_lines(centre, semi, axes, points: int = 48) -> list[np.ndarray]:
    """The three principal cross-sections of an ellipsoid, as closed 3-D polylines."""
    t = np.linspace(0.0, 2.0 * np.pi, points)
    lines = []
    for i, j in ((0, 1), (1, 2), (0, 2)):
        ring = np.outer(np.cos(t), semi[i] * axes[:, i]) + np.outer(np.sin(t), semi[j] * axes[:, j])
        lines.append(centre + ring)
    return lines


def _envelope_lines(envelope, pose: np.ndarray) -> list[np.ndarray]:
    """Outline of an envelope (:class:`dynsimp.model.Envelope`; ``None``: nothing) placed in the
    link frame of pose ``pose``, in the world frame: a box's edges, a cylinder's rims and four
    generators, an ellipsoid's or a sphere's principal cross-sections (a mesh's envelope is its
    bounding ellipsoid, drawn as one)."""
    if envelope is None:
        return []
    R = pose[:3, :3] @ np.asarray(envelope.rotation, dtype=float)
    centre = pose[:3, :3] @ np.asarray(envelope.centre, dtype=float) + pose[:3, 3]
    kind, size = envelope.kind, np.asarray(envelope.size, dtype=float)
    if kind == "box":
        half = size / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
        world = corners @ R.T + centre
        return [world[[a, b]] for a, b in edges]
    if kind == "cylinder":
        radius, half = size[0], size[1] / 2
        t = np.linspace(0.0, 2.0 * np.pi, 48)
        lines = []
        for z in (-half, half):
            ring = np.column_stack([radius * np.cos(t), radius * np.sin(t), np.full_like(t, z)])
            lines.append(ring @ R.T + centre)
        for angle in np.arange(4) * np.pi / 2:
            x, y = radius * np.cos(angle), radius * np.sin(angle)
            lines.append(np.array([[x, y, -half], [x, y, half]]) @ R.T + centre)
        return lines
    return _ellipse_lines(centre, np.asarray(envelope.semi_axes, dtype=float), R)


#: Colours of envelopes: those the design keeps its mass in, and the grown ones a goal would need.
ENVELOPE, NEEDED = "#2b8a3e", "#c92a2a"

#: Every colour a figure draws data in, with its meaning (the page's legend; a test holds the
#: figures to it). Axes, grids and joint axes are grey or black.
LEGEND = ((ORIGINAL, "original arm"), (DESIGN, "design"), (ENVELOPE, "envelope (room for the mass)"),
          (NEEDED, "envelope the goal needs"), (LIMIT, "effort limit / tolerance"))


def drawn_envelopes(robot: Robot) -> tuple:
    """The envelopes an arm drawing shows without a design: per link its URDF collision geometry
    (:func:`dynsimp.io.geometry.collision_envelopes`), else its model file's ``envelope:`` entry,
    else ``None`` (the default ellipsoids of the synthesis are drawn only with a design)."""
    from ..io.geometry import collision_envelopes

    collision = collision_envelopes(robot)
    return tuple(c or link.envelope for c, link in zip(collision, robot.links, strict=True))


def _draw_arm(ax, robot: Robot, colour: str, label: str | None, counterweights=(), envelopes=None,
              needed=None) -> np.ndarray:
    """Draw one arm on a 3-D axes; returns every point drawn (for common limits). ``envelopes``
    (per link, default: each link's own ``envelope``) in green, ``needed`` (per link, grown
    envelopes a goal would need) dashed in red."""
    envelopes = tuple(link.envelope for link in robot.links) if envelopes is None else envelopes
    needed = needed or (None,) * robot.dof
    base, frames = arm_frames(robot)
    reach = max(1e-3, sum(np.linalg.norm(f[2][:3, 3] - f[0]) + 0.0 for f in frames))
    axis_half = 0.08 * reach
    drawn = [base[:3, 3]]
    previous = base[:3, 3]
    for k, ((joint_point, direction, pose), link) in enumerate(zip(frames, robot.links, strict=True), start=1):
        path = np.array([previous, joint_point, pose[:3, 3]])
        ax.plot(*path.T, color=colour, lw=2.5, solid_capstyle="round", label=label if k == 1 else None)
        axis = np.array([joint_point - axis_half * direction, joint_point + axis_half * direction])
        ax.plot(*axis.T, color="#333333", lw=1.2, ls="--")
        ax.text(*(joint_point + 0.5 * axis_half * direction), f" {k}", color="#333333", fontsize=8)
        inertial = link.inertial
        if inertial.mass > 0:
            centre = pose[:3, :3] @ np.asarray(inertial.com) + pose[:3, 3]
            ax.scatter(*centre, color=colour, s=18, depthshade=False, edgecolors="black", linewidths=0.5)
            semi, axes = inertia_ellipsoid(inertial.mass, inertial.tensor)
            for line in _ellipse_lines(centre, semi, pose[:3, :3] @ axes):
                ax.plot(*line.T, color=colour, lw=0.7, alpha=0.6)
                drawn.extend(line)
            drawn.append(centre)
        for line in _envelope_lines(envelopes[k - 1], pose):
            ax.plot(*line.T, color=ENVELOPE, lw=0.7, alpha=0.7)
            drawn.extend(line)
        for line in _envelope_lines(needed[k - 1], pose):
            ax.plot(*line.T, color=NEEDED, lw=0.8, ls="--", alpha=0.8)
            drawn.extend(line)
        drawn.extend(path)
        drawn.extend(axis)
        previous = pose[:3, 3]
    for cw in counterweights:
        pose = frames[cw.link - 1][2]
        point = pose[:3, :3] @ np.asarray(cw.position) + pose[:3, 3]
        ax.scatter(*point, color=colour, marker="s", s=10 + 40 * min(1.0, cw.mass), depthshade=False)
        drawn.append(point)
    return np.array(drawn)


def arm_svg(robot: Robot, design: Robot | None = None, counterweights=(), size: float = 4.6, envelopes=None,
            needed=None) -> str:
    """The arm at its zero configuration; with ``design``, the original and the design side by
    side on the same axes limits (counterweights as squares on the design). ``envelopes`` (per
    link, default: each link's own) are drawn on every panel; ``needed`` (per link: the grown
    envelopes a goal would need) on one more panel of the original."""
    from matplotlib.figure import Figure

    panels = [(robot, BEFORE, "original", (), None)]
    if design is not None:
        panels.append((design, AFTER, "design", counterweights, None))
    if needed is not None:
        panels.append((robot, BEFORE, "envelopes the goal needs", (), needed))
    figure = Figure(figsize=(size * len(panels), size))
    axes = [figure.add_subplot(1, len(panels), i + 1, projection="3d") for i in range(len(panels))]
    points = []
    for ax, (arm, colour, label, cws, grown) in zip(axes, panels, strict=True):
        points.append(_draw_arm(ax, arm, colour, label, cws, envelopes, grown))
        if len(panels) > 1:
            ax.set_title(label, fontsize=10)
    every = np.vstack(points)
    low, high = every.min(axis=0), every.max(axis=0)
    centre, half = (low + high) / 2, max(1e-3, float((high - low).max()) / 2 * 1.05)
    for ax in axes:
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x [m]", fontsize=8)
        ax.set_ylabel("y [m]", fontsize=8)
        ax.set_zlabel("z [m]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.view_init(elev=22, azim=-58)
    figure.subplots_adjust(left=0.02, right=0.95, bottom=0.03, top=0.95, wspace=0.1)
    return svg_of(figure)


def sweep_svg(title: str, curves: list[dict], unit: str, size: tuple[float, float] = (3.3, 2.3)) -> str:
    """One element against joint values: ``curves`` are ``{"x", "y", "label", "colour", "dash"}``;
    before/after curves share the axes."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=size)
    ax = figure.add_subplot()
    for c in curves:
        ax.plot(c["x"], c["y"], color=c["colour"], ls="--" if c.get("dash") else "-", lw=1.4, label=c["label"])
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("joint value [rad or m]", fontsize=8)
    ax.set_ylabel(unit, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, frameon=False)
    figure.subplots_adjust(left=0.19, right=0.97, bottom=0.2, top=0.88)
    return svg_of(figure)


def torques_svg(t: np.ndarray, before: np.ndarray, after: np.ndarray | None, limits=None) -> str:
    """Each joint's torque along a motion, the original and the design, one panel per joint;
    ``limits`` (per joint, ``None``: none) drawn where the curves come within half of them."""
    from matplotlib.figure import Figure

    n = before.shape[1]
    columns = min(n, 3)
    rows = -(-n // columns)
    figure = Figure(figsize=(3.4 * columns, 2.1 * rows))
    axes = figure.subplots(rows, columns, squeeze=False, sharex=True)
    for j in range(rows * columns):
        ax = axes[j // columns][j % columns]
        if j >= n:
            ax.set_visible(False)
            continue
        ax.plot(t, before[:, j], color=ORIGINAL, lw=1.4, label="original")
        if after is not None:
            ax.plot(t, after[:, j], color=DESIGN, lw=1.4, label="design")
        limit = limits[j] if limits is not None and j < len(limits) else None
        top = max(np.abs(before[:, j]).max(), 0.0 if after is None else np.abs(after[:, j]).max())
        if limit is not None and top >= 0.5 * limit:
            for sign in (1, -1):
                ax.axhline(sign * limit, color=LIMIT, ls="--", lw=0.9, label="effort limit" if sign > 0 else None)
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if j // columns == rows - 1:
            ax.set_xlabel("time [s]", fontsize=8)
    axes[0][0].legend(fontsize=7, frameon=False)
    figure.subplots_adjust(left=0.07, right=0.98, bottom=0.22 / rows, top=1 - 0.12 / rows, wspace=0.25,
                           hspace=0.35)
    return svg_of(figure)


def sweeps_svg(title: str, panels: list[dict], unit: str, height: float = 2.1) -> str:
    """One element swept along each joint it depends on, one panel per joint (sharing the
    element axis). A panel is ``{"label", "x", "curves", "bands"}``: ``curves`` are ``{"y",
    "design": bool, "style": i}`` (:data:`STYLES`: the configuration the other joints are held
    at), ``bands`` ``{"low", "high", "design": bool}`` the element's range over the sampled
    states, shaded behind the curves."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    columns = max(1, len(panels))
    figure = Figure(figsize=(0.6 + 2.05 * columns, height))
    axes = figure.subplots(1, columns, squeeze=False, sharey=True)[0]
    for ax, panel in zip(axes, panels, strict=True):
        for band in panel.get("bands", ()):
            colour = DESIGN if band["design"] else ORIGINAL
            ax.axhspan(band["low"], band["high"], color=colour, alpha=0.10, lw=0)
        for c in panel["curves"]:
            colour = DESIGN if c["design"] else ORIGINAL
            ax.plot(panel["x"], c["y"], color=colour, ls=STYLES[c["style"] % len(STYLES)], lw=1.2)
        ax.set_xlabel(panel["label"], fontsize=8)
        ax.tick_params(labelsize=7)
        ax.xaxis.set_major_locator(MaxNLocator(4))  # few ticks: each is drawn as text paths, for every panel
        ax.grid(alpha=0.3)
    axes[0].yaxis.set_major_locator(MaxNLocator(5))
    axes[0].set_ylabel(unit, fontsize=8)
    figure.suptitle(title, fontsize=9, x=0.02, ha="left")
    left = 0.62 / (0.6 + 2.05 * columns)
    figure.subplots_adjust(left=left, right=0.98, bottom=0.24, top=0.84, wspace=0.12)
    return svg_of(figure)


def targeted_svg(labels: list[str], before: list[float], after: list[float] | None, tolerance: float,
                 floor: float = 1e-17) -> str:
    """The figure a goal is judged by, per element it targets (spread of an element made
    constant, largest value of one made zero or of a balanced torque), original and design, on
    a log axis with the tolerance; values below ``floor`` are drawn at it."""
    from matplotlib.figure import Figure

    n = len(labels)
    figure = Figure(figsize=(6.4, 0.55 + 0.2 * n * (2 if after is not None else 1)))
    ax = figure.add_subplot()
    y = np.arange(n)[::-1].astype(float)
    height = 0.38 if after is not None else 0.7
    ax.barh(y + (height / 2 if after is not None else 0), np.maximum(before, floor), height=height, color=ORIGINAL)
    if after is not None:
        ax.barh(y - height / 2, np.maximum(after, floor), height=height, color=DESIGN)
    ax.axvline(tolerance, color=LIMIT, ls="--", lw=1.0)
    ax.set_xscale("log")
    ax.set_xlim(left=floor / 3)
    ax.set_yticks(y, labels, fontsize=7)
    ax.tick_params(axis="x", labelsize=7)
    ax.grid(alpha=0.3, axis="x")
    left = (0.2 + 0.06 * max(len(label) for label in labels)) / figure.get_figwidth()  # room for the labels
    figure.subplots_adjust(left=min(0.45, left), right=0.98, bottom=0.35 / figure.get_figheight() + 0.02,
                           top=1 - 0.12 / figure.get_figheight())
    return svg_of(figure)
