"""Collision geometry of a URDF as link envelopes (:class:`dynsimp.model.Envelope`).

For each chain link of a robot read from a URDF, :func:`collision_envelopes` reads the
``<collision><geometry>`` of the URDF links welded into it (the moving link, the links on fixed
joints below it and the subtrees of locked joints, exactly as :mod:`dynsimp.io.urdf` lumps
their inertia), each placed in the chain link's frame by its ``<collision><origin>`` and the
fixed joints' origins:

* one ``<box>``, ``<cylinder>`` or ``<sphere>`` becomes that shape;
* a ``<mesh>``, or several shapes, become the **minimum-volume ellipsoid** holding them (the
  convex hull's vertices; primitives by points on polytopes that contain them), with the
  **oriented bounding box** of the same points attached for its slab constraints. Meshes (STL,
  OBJ, DAE, ...) are read with trimesh, their ``scale`` applied. ``package://PKG/path`` is looked
  up next to the URDF file (a directory named ``PKG`` among the file's ancestors, or beside one)
  and then in every directory of ``ROS_PACKAGE_PATH`` (``DIR/PKG`` or ``DIR`` named ``PKG``);
  ``file://`` and plain paths are taken relative to the URDF's directory.

The URDF is read again from :attr:`Robot.source`, so loading a URDF never touches its meshes;
only the synthesis does, when it needs the envelopes.

One command asks for the envelopes many times (every fix it tries solves the program again), so
the two costly steps are remembered for the life of the process, keyed by what they are computed
from: a mesh's hull by the file (its path, inode, size and time stamp in nanoseconds: a file
rewritten is read anew) or else the hash of its bytes, and its scale; a body's ellipsoid and box
by the hash of its points (:data:`CACHE_SIZE` entries each, oldest dropped first;
:func:`clear_cache` empties them). Between runs, a body's bounding ellipsoid and box are kept on
disk, named by the hash of its shapes, placements and mesh bytes (:mod:`dynsimp.io.envelope_cache`:
``DYNSIMP_CACHE_DIR=off`` turns that off), so a later run reads no mesh at all.

Example:
    >>> from dynsimp.io.urdf import parse_urdf
    >>> robot = parse_urdf('''
    ... <robot name="r"><link name="b"/>
    ...   <joint name="j" type="continuous"><parent link="b"/><child link="c"/></joint>
    ...   <link name="c">
    ...     <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
    ...     <inertial><origin xyz="0 0 0.2"/><mass value="1"/>
    ...       <inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    ...   </link></robot>''')
    >>> env = collision_envelopes(robot)[0]
    >>> env.kind, env.size, env.origin.xyz
    ('cylinder', (0.05, 0.4), (0.0, 0.0, 0.2))
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import math
import os
import xml.etree.ElementTree as ET
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np

from ..model import KINDS, MAX_LENGTH, Envelope, ModelError, Origin, Robot, matrix_rpy, rpy_matrix
from .strict import read_bytes

__all__ = ["CACHE_SIZE", "clear_cache", "collision_envelopes", "minimum_volume_ellipsoid", "resolve_mesh_path"]

#: Sides of the polygons that stand for circles when cylinders and spheres enter a union.
_CIRCLE_SIDES = 32

#: Entries kept by each of the two caches (mesh hulls, bounding ellipsoids); see the module docstring.
CACHE_SIZE = 256

_HULLS: OrderedDict[tuple, np.ndarray] = OrderedDict()
_BOUNDS: OrderedDict[tuple, Envelope] = OrderedDict()
_DIGESTS: OrderedDict[tuple, bytes] = OrderedDict()


def clear_cache() -> None:
    """Forget the mesh hulls and bounding ellipsoids computed so far (see the module docstring).

    Example:
        >>> clear_cache()
    """
    _HULLS.clear()
    _BOUNDS.clear()
    _DIGESTS.clear()


def _remember(cache: OrderedDict, key: tuple, value):
    cache[key] = value
    while len(cache) > CACHE_SIZE:
        cache.popitem(last=False)
    return value


def _digest(*parts: bytes) -> bytes:
    h = hashlib.blake2b(digest_size=20)
    for part in parts:
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.digest()


def collision_envelopes(robot: Robot, wanted=None) -> tuple[Envelope | None, ...]:
    """Per chain link, the envelope of its collision geometry (``None``: the link has none, or the
    robot was not read from a URDF). Errors name the URDF file, the link and the field.
    ``wanted`` (0-based link indices; default all): the others' meshes are not read (``None``)."""
    src = robot.source
    if src is None or src.format != "urdf":
        return (None,) * robot.dof
    root = ET.fromstring(src.text)
    base_dir = Path(src.file).parent if src.file != "<string>" else Path.cwd()
    links = {elem.get("name"): elem for elem in root.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    has_parent = set()
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue
        children.setdefault(parent.get("link"), []).append(joint)
        has_parent.add(child.get("link"))
    chain = {name: k for k, name in enumerate(robot.joint_names)}
    shapes: list[list[tuple[str, ET.Element, np.ndarray]]] = [[] for _ in range(robot.dof)]
    roots = [name for name in links if name not in has_parent]
    stack: list[tuple[str, int, np.ndarray]] = [(roots[0], -1, np.eye(4))] if roots else []
    while stack:  # the same walk as dynsimp.io.urdf: chain joints start a body, others weld
        name, body, pose = stack.pop()
        if body >= 0 and name in links:
            for collision in links[name].findall("collision"):
                where = {"file": src.file, "link": name}
                origin = _origin(collision.find("origin"), where)
                shapes[body].append((name, collision.find("geometry"), pose @ origin))
        for joint in children.get(name, []):
            child = joint.find("child").get("link")
            if joint.get("name") in chain:
                stack.append((child, chain[joint.get("name")], np.eye(4)))
            else:
                where = {"file": src.file, "joint": joint.get("name")}
                stack.append((child, body, pose @ _origin(joint.find("origin"), where)))
    return tuple(
        _body_envelope(parts, base_dir, src.file) if wanted is None or k in wanted else None
        for k, parts in enumerate(shapes)
    )


def _origin(elem: ET.Element | None, where: dict) -> np.ndarray:
    if elem is None:
        return np.eye(4)
    values = []
    for key in ("xyz", "rpy"):
        text = elem.get(key, "0 0 0")
        try:
            vec = [float(v) for v in text.split()]
        except ValueError:
            vec = []
        if len(vec) != 3 or not all(map(math.isfinite, vec)):
            raise ModelError(f"expected 3 finite numbers, got {text!r}", field=f"collision.origin.{key}", **where)
        values.append(vec)
    return Origin(tuple(values[0]), tuple(values[1])).matrix


def _size(elem: ET.Element, attr: str, count: int, where: dict, fld: str) -> tuple[float, ...]:
    text = elem.get(attr)
    try:
        values = tuple(float(v) for v in (text or "").split())
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) and v > 0 for v in values):
        raise ModelError(
            f"expected {count} positive number{'s' if count > 1 else ''}, got {text!r}", field=fld, **where
        )
    return values


def _body_envelope(parts: list[tuple[str, ET.Element | None, np.ndarray]], base_dir: Path, file: str):
    if not parts:
        return None
    names = sorted({link for link, _, _ in parts})
    what = "mesh" if len(parts) == 1 else f"{len(parts)} shapes"
    source = f"collision {what} of {', '.join(names)}"
    key = _stored_key(parts, base_dir)  # a body bounded from points: kept on disk between runs
    if key is not None:
        from . import envelope_cache

        stored = envelope_cache.load(key)
        if stored is not None:
            return _tagged(stored, source)
    points = []
    for link, geometry, pose in parts:
        where = {"file": file, "link": link}
        shape = None if geometry is None else next(iter(geometry), None)
        if shape is None:
            raise ModelError("<collision> without a shape in <geometry>", field="collision.geometry", **where)
        tag = shape.tag
        fld = f"collision.geometry.{tag}"
        if tag == "box":
            envelope = Envelope("box", _size(shape, "size", 3, where, f"{fld}.size"), Origin.from_matrix(pose))
        elif tag == "cylinder":
            radius = _size(shape, "radius", 1, where, f"{fld}.radius")[0]
            length = _size(shape, "length", 1, where, f"{fld}.length")[0]
            envelope = Envelope("cylinder", (radius, length), Origin.from_matrix(pose))
        elif tag == "sphere":
            envelope = Envelope("sphere", _size(shape, "radius", 1, where, f"{fld}.radius"), Origin.from_matrix(pose))
        elif tag == "mesh":
            envelope = None
            local = _mesh_points(shape, base_dir, where)
            points.append(local @ pose[:3, :3].T + pose[:3, 3])
        else:
            raise ModelError(f"unknown collision shape <{tag}>", field="collision.geometry", **where)
        if envelope is not None:
            if len(parts) == 1:
                return _tagged(envelope, f"collision {tag} of {link}")
            points.append(_polytope(envelope))
    envelope = _bounding(np.vstack(points), file, names[0])
    if key is not None:
        from . import envelope_cache

        envelope_cache.store(key, envelope)
    return _tagged(envelope, source)


def _stored_key(parts: list[tuple[str, ET.Element | None, np.ndarray]], base_dir: Path) -> bytes | None:
    """What a body's bounding ellipsoid is computed from, hashed (:mod:`dynsimp.io.envelope_cache`):
    per shape its tag, attributes and placement, and a mesh's bytes. ``None`` when the body is one
    primitive (nothing to compute), when caching on disk is off, or when something is wrong with
    the geometry: the computation then says what, naming file, link and field."""
    from .envelope_cache import cache_dir

    if len(parts) == 1 and parts[0][1] is not None and next(iter(parts[0][1]), None) is not None \
            and next(iter(parts[0][1])).tag in ("box", "cylinder", "sphere"):
        return None
    if cache_dir() is None:
        return None
    pieces: list[bytes] = []
    for _, geometry, pose in parts:
        shape = None if geometry is None else next(iter(geometry), None)
        if shape is None:
            return None
        pieces += [shape.tag.encode(), repr(sorted(shape.attrib.items())).encode(), np.asarray(pose, float).tobytes()]
        if shape.tag == "mesh":
            path, _ = resolve_mesh_path(shape.get("filename") or "", base_dir)
            digest = None if path is None else _file_digest(path)
            if digest is None:
                return None
            pieces.append(digest)
    return _digest(*pieces)


def _file_digest(path: Path) -> bytes | None:
    """The hash of a file's bytes (remembered by its stat for the process), ``None`` if unreadable."""
    stat_key = _file_key(path, "digest", np.zeros(0))
    if stat_key is not None and stat_key in _DIGESTS:
        return _DIGESTS[stat_key]
    try:
        data = read_bytes(path)
    except ModelError:
        return None
    digest = _digest(data)
    return digest if stat_key is None else _remember(_DIGESTS, stat_key, digest)


def _tagged(envelope: Envelope, source: str) -> Envelope:
    from dataclasses import replace

    return replace(envelope, source=source)


def resolve_mesh_path(filename: str, base_dir: Path) -> tuple[Path | None, list[Path]]:
    """Where a URDF mesh ``filename`` is: ``(path or None, the places looked in)``.

    Example:
        >>> resolve_mesh_path("package://nowhere_pkg/m.stl", Path("/"))[0] is None
        True
    """
    tried: list[Path] = []
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        roots = []
        for ancestor in [base_dir.resolve(), *base_dir.resolve().parents]:
            roots += [ancestor] if ancestor.name == package else []
            roots.append(ancestor / package)
        for entry in filter(None, os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep)):
            entry_path = Path(entry)
            roots += [entry_path] if entry_path.name == package else []
            roots.append(entry_path / package)
        for root in roots:
            if root.is_dir():
                candidate = root / rest
                tried.append(candidate)
                if _present(candidate):
                    return candidate, tried
        return None, tried
    path = Path(filename[len("file://") :] if filename.startswith("file://") else filename)
    candidate = path if path.is_absolute() else base_dir / path
    tried.append(candidate)
    return (candidate if _present(candidate) else None), tried


def _present(path: Path) -> bool:
    """A name that is there and not a folder: a FIFO or device is found, then refused by name."""
    return os.path.exists(path) and not path.is_dir()


def _mesh_points(shape: ET.Element, base_dir: Path, where: dict) -> np.ndarray:
    """The convex-hull vertices of a mesh, scaled, in the collision frame (read-only: shared)."""
    filename = shape.get("filename")
    if not filename:
        raise ModelError("<mesh> without a filename", field="collision.geometry.mesh.filename", **where)
    path, tried = resolve_mesh_path(filename, base_dir)
    fld = "collision.geometry.mesh.filename"
    if path is None:
        looked = f" (looked for {', '.join(map(str, tried[:4]))}{' ...' if len(tried) > 4 else ''})" if tried else ""
        raise ModelError(
            f"cannot find mesh {filename!r}{looked}; set ROS_PACKAGE_PATH, give the link's envelope with "
            "--envelope LINK:TYPE:SIZES, or use --no-envelope",
            field=fld,
            **where,
        )
    scale = np.ones(3)
    if shape.get("scale"):
        scale = np.array(_size(shape, "scale", 3, where, "collision.geometry.mesh.scale"))
    suffix = path.suffix.lstrip(".").lower()
    # the same file, unchanged since it was read (its identity, type, size and time stamp in ns)
    stat_key = _file_key(path, suffix, scale)
    seen = _HULLS.get(stat_key) if stat_key is not None else None
    if seen is not None:
        _HULLS.move_to_end(stat_key)
        return seen
    # a regular file of at most 32 MiB, read by us: trimesh would block on a FIFO and read 2 GiB whole
    try:
        data = read_bytes(path)
    except ModelError as exc:
        raise ModelError(f"mesh {str(path)!r}: {exc.message}", field=fld, **where) from None
    # else by its bytes: the same mesh under another name is not read again
    key = (suffix, _digest(data), scale.tobytes())
    hit = _HULLS.get(key)
    if hit is not None:
        _HULLS.move_to_end(key)
        return hit if stat_key is None else _remember(_HULLS, stat_key, hit)
    import trimesh

    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=suffix, force="mesh")
        vertices = np.asarray(mesh.vertices, dtype=float)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise ModelError(f"cannot read mesh {str(path)!r}: {exc}", field=fld, **where) from None
    if len(vertices) < 4 or not np.all(np.isfinite(vertices)):
        raise ModelError(f"mesh {str(path)!r} has no usable vertices", field=fld, **where)
    vertices = vertices * scale
    with contextlib.suppress(Exception):  # a flat mesh has no 3-D hull; all its vertices then
        vertices = np.asarray(trimesh.convex.convex_hull(vertices).vertices, dtype=float)
    vertices = np.array(vertices, dtype=float)  # its own copy, read-only: every later call shares it
    vertices.flags.writeable = False
    if stat_key is not None:
        _remember(_HULLS, stat_key, vertices)
    return _remember(_HULLS, key, vertices)


def _file_key(path: Path, suffix: str, scale: np.ndarray) -> tuple | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (str(path), st.st_dev, st.st_ino, st.st_mode, st.st_size, st.st_mtime_ns, suffix, scale.tobytes())


def _polytope(envelope: Envelope) -> np.ndarray:
    """Points (link frame) whose convex hull contains the primitive shape."""
    R, c = envelope.rotation, envelope.centre
    if envelope.kind == "box":
        half = np.asarray(envelope.size) / 2.0
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    elif envelope.kind == "cylinder":
        r, length = envelope.size
        t = np.linspace(0.0, 2.0 * math.pi, _CIRCLE_SIDES, endpoint=False)
        ring = r / math.cos(math.pi / _CIRCLE_SIDES) * np.column_stack([np.cos(t), np.sin(t)])
        local = np.vstack([np.column_stack([ring, np.full(len(t), z)]) for z in (-length / 2, length / 2)])
    else:  # a sphere: an octahedron-free, simple circumscribing set: the cube around it
        r = envelope.size[0]
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * r
    return local @ R.T + c


def minimum_volume_ellipsoid(points: np.ndarray, tolerance: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(centre, rotation, semi_axes)`` of the smallest-volume ellipsoid holding ``points``.

    Khachiyan's algorithm (the dual of ``max log det A`` subject to ``|A p + b| <= 1``: weights on
    the points, each step moving weight to the point farthest out) on the convex hull's vertices,
    run until the relative step is below ``tolerance``; the result is then scaled so that every
    point is inside to round-off, so it always bounds the points and is at most a factor
    a little larger in volume than the true minimum (at most 0.5 % on the Panda's links, at the default).
    Flat point sets get a thickness of ``1e-3`` of their extent.

    Example:
        >>> cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        >>> centre, rotation, axes = minimum_volume_ellipsoid(cube)
        >>> np.round(axes, 4).tolist()   # sqrt(3): the sphere through the corners
        [1.7321, 1.7321, 1.7321]
    """
    from scipy.spatial import ConvexHull, QhullError

    P = np.asarray(points, dtype=float)
    mid = (P.max(axis=0) + P.min(axis=0)) / 2.0
    extent = float(np.abs(P - mid).max()) or 1.0
    X = (P - mid) / extent
    # thicken flat sets along their thin directions, so the ellipsoid has a volume
    _, s, vt = np.linalg.svd(X - X.mean(axis=0), full_matrices=False)
    thin = [vt[i] for i in range(len(s)) if s[i] <= 1e-6 * max(s[0], 1e-300)]
    if thin:
        X = np.vstack([X, *[X + 1e-3 * v for v in thin], *[X - 1e-3 * v for v in thin]])
    with contextlib.suppress(QhullError):
        X = X[ConvexHull(X).vertices]
    n, d = len(X), 3
    lifted = np.column_stack([X, np.ones(n)])  # (n, 4)
    u = np.full(n, 1.0 / n)
    for _ in range(100_000):
        V = lifted.T @ (lifted * u[:, None])
        reach = np.einsum("ij,ij->i", lifted @ np.linalg.inv(V), lifted)
        j = int(np.argmax(reach))
        step = (reach[j] - d - 1.0) / ((d + 1.0) * (reach[j] - 1.0))
        u *= 1.0 - step
        u[j] += step
        if step < tolerance:
            break
    centre = X.T @ u
    covariance = (X * u[:, None]).T @ X - np.outer(centre, centre)
    shape = np.linalg.inv(d * covariance)  # (x - c)^T shape (x - c) <= 1
    w, V = np.linalg.eigh(shape)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    axes = 1.0 / np.sqrt(np.clip(w, 1e-300, None))
    # scale until every point is inside (the iteration stops slightly short of the optimum)
    far = np.sqrt(np.max(np.sum((((X - centre) @ V) / axes) ** 2, axis=1)))
    axes = axes * max(far, 1.0) * (1.0 + 1e-9)
    return mid + extent * centre, V, extent * axes


def _bounding(points: np.ndarray, file: str, link: str) -> Envelope:
    """The minimum-volume ellipsoid of ``points``, with their oriented bounding box attached
    (remembered by the points' hash: the same body asked again costs nothing)."""
    points = np.ascontiguousarray(points, dtype=float)
    key = (points.shape, _digest(points.tobytes()))
    hit = _BOUNDS.get(key)
    if hit is not None:
        _BOUNDS.move_to_end(key)
        return hit
    import trimesh

    try:
        centre, rotation, axes = minimum_volume_ellipsoid(points)
    except ValueError as exc:
        raise ModelError(str(exc), file=file, link=link, field="collision") from None
    box = None
    try:
        transform, extents = trimesh.bounds.oriented_bounds(points)
        to_box = np.linalg.inv(transform)  # oriented_bounds returns the map points -> box frame
        extents = np.maximum(np.asarray(extents, dtype=float), 1e-3 * float(np.max(extents)))
        box = (Origin.from_matrix(to_box), tuple(float(v) * (1 + 1e-9) for v in extents))
    except Exception:  # degenerate sets: the ellipsoid alone
        box = None
    ellipsoid_origin = Origin(tuple(float(v) for v in centre), matrix_rpy(rotation))
    # the rpy round trip must give the same rotation, else the ellipsoid would be turned
    assert np.allclose(rpy_matrix(ellipsoid_origin.rpy), rotation, atol=1e-9)
    return _remember(_BOUNDS, key, Envelope("ellipsoid", tuple(float(v) for v in axes), ellipsoid_origin, box))


# ---------------------------------------------------------------------------------------------
# envelopes from a model file's entry and from the --envelope option


def envelope_from_spec(spec: Any, *, file: str | None = None, link: str | None = None) -> Envelope:
    """An envelope from its model-file mapping.

    ``{type: box, size: [x, y, z]}``, ``{type: cylinder, radius: r, length: l}``,
    ``{type: sphere, radius: r}``, ``{type: ellipsoid, semi_axes: [a, b, c]}``, each with an
    optional ``origin: {xyz: [...], rpy: [...]}`` in the link frame (cylinder along its own z).

    Example:
        >>> envelope_from_spec({"type": "cylinder", "radius": 0.05, "length": 0.4}).size
        (0.05, 0.4)
        >>> envelope_from_spec({"type": "cone"}, file="arm.yaml", link="link2")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: arm.yaml: link link2: envelope.type: unknown envelope type 'cone'; use one of ...
    """

    def fail(message: str, fld: str) -> None:
        raise ModelError(message, file=file, link=link, field=fld)

    def number(value: Any, fld: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            fail(f"expected a number, got {value!r}", fld)
        from .strict import strict_number  # decimal text only, as every reader (no "1_0")

        try:
            result = strict_number(value)
        except ValueError:
            fail(f"expected a number, got {value!r}", fld)
        if not 0 < result <= MAX_LENGTH:
            fail(f"expected a positive length of at most {MAX_LENGTH:g} m, got {value!r}", fld)
        return result

    def numbers(value: Any, fld: str, count: int) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or len(value) != count:
            fail(f"expected a list of {count} numbers, got {value!r}", fld)
        return tuple(number(v, f"{fld}[{i}]") for i, v in enumerate(value))

    if not isinstance(spec, dict):
        fail(f"expected a mapping with 'type', got {spec!r}", "envelope")
    kind = spec.get("type")
    if kind not in KINDS:
        fail(f"unknown envelope type {kind!r}; use one of {', '.join(KINDS)}", "envelope.type")
    keys = {"box": {"size"}, "cylinder": {"radius", "length"}, "sphere": {"radius"}, "ellipsoid": {"semi_axes"}}[kind]
    unknown = set(spec) - keys - {"type", "origin", "box"}
    if unknown:
        fail(f"unknown key(s) {sorted(unknown)} for a {kind}; allowed: {sorted(keys | {'type', 'origin'})}", "envelope")
    missing = sorted(keys - set(spec))
    if missing:
        fail(f"a {kind} needs {', '.join(missing)}", f"envelope.{missing[0]}")
    if kind == "box":
        size = numbers(spec["size"], "envelope.size", 3)
    elif kind == "cylinder":
        size = (number(spec["radius"], "envelope.radius"), number(spec["length"], "envelope.length"))
    elif kind == "sphere":
        size = (number(spec["radius"], "envelope.radius"),)
    else:
        size = numbers(spec["semi_axes"], "envelope.semi_axes", 3)
    origin = _spec_origin(spec.get("origin"), "envelope.origin", fail)
    box = None
    if spec.get("box") is not None:
        raw = spec["box"]
        if not isinstance(raw, dict) or "size" not in raw:
            fail(f"expected a mapping with 'size' (and 'origin'), got {raw!r}", "envelope.box")
        box_origin = _spec_origin(raw.get("origin"), "envelope.box.origin", fail)
        box = (box_origin, numbers(raw["size"], "envelope.box.size", 3))
    return Envelope(kind, size, origin, box, source="model file")


def _spec_origin(raw: Any, fld: str, fail) -> Origin:
    if raw is None:
        return Origin()
    if not isinstance(raw, dict) or set(raw) - {"xyz", "rpy"}:
        fail(f"expected a mapping with 'xyz' and/or 'rpy', got {raw!r}", fld)
    parts = []
    for key in ("xyz", "rpy"):
        value = raw.get(key, [0.0, 0.0, 0.0])
        if not isinstance(value, list | tuple) or len(value) != 3:
            fail(f"expected a list of 3 numbers, got {value!r}", f"{fld}.{key}")
        from .strict import strict_number

        try:
            vec = tuple(strict_number(v) for v in value)
        except (TypeError, ValueError):
            fail(f"expected a list of 3 numbers, got {value!r}", f"{fld}.{key}")
        if not all(map(math.isfinite, vec)):
            fail(f"values must be finite, got {value!r}", f"{fld}.{key}")
        parts.append(vec)
    return Origin(*parts)


def parse_envelope_option(text: str) -> tuple[str, Envelope | None]:
    """``LINK:TYPE:SIZES[:X,Y,Z[:ROLL,PITCH,YAW]]`` (the ``--envelope`` option) or ``LINK:none``.

    ``LINK`` is a link number 1..n or a link name; ``SIZES`` are comma-separated: ``box:X,Y,Z``
    (full sizes), ``cylinder:R,LENGTH`` (along the envelope's z), ``sphere:R``,
    ``ellipsoid:A,B,C`` (semi-axes); then the centre in the link frame and the roll-pitch-yaw
    of the shape (rad). ``none`` removes the link's envelope. Returns ``(LINK, envelope)``.

    Example:
        >>> parse_envelope_option("link3:sphere:0.1")[1].size
        (0.1,)
        >>> parse_envelope_option("2:box:0.4,0.1")
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: --envelope: '2:box:0.4,0.1': a box needs 3 size(s) (size), got 2
    """
    parts = text.strip().split(":")

    def fail(message: str) -> None:
        raise ModelError(f"{text!r}: {message}", field="--envelope")

    if len(parts) == 2 and parts[1].strip().lower() == "none" and parts[0]:
        return parts[0].strip(), None
    if len(parts) < 3 or len(parts) > 5 or not parts[0]:
        fail("expected LINK:TYPE:SIZES[:X,Y,Z[:ROLL,PITCH,YAW]] (TYPE box, cylinder, sphere or ellipsoid) or LINK:none")
    link, kind = parts[0].strip(), parts[1].strip().lower()
    if kind not in KINDS:
        fail(f"unknown envelope type {kind!r}; use one of {', '.join(KINDS)}")

    def numbers(chunk: str, what: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in chunk.split(",") if v.strip())
        except ValueError:
            fail(f"{what} must be comma-separated numbers, got {chunk!r}")
        if not all(map(math.isfinite, values)):
            fail(f"{what} must be finite numbers, got {chunk!r}")
        return values

    size = numbers(parts[2], "the sizes")
    xyz = numbers(parts[3], "the centre") if len(parts) > 3 else (0.0, 0.0, 0.0)
    rpy = numbers(parts[4], "the roll, pitch, yaw") if len(parts) > 4 else (0.0, 0.0, 0.0)
    if len(xyz) != 3 or len(rpy) != 3:
        fail("the centre and the roll, pitch, yaw need 3 numbers each")
    try:
        return link, Envelope(kind, size, Origin(xyz, rpy), source="command line")
    except ModelError as exc:
        fail(exc.message)
        raise  # unreachable
