"""The envelopes from collision meshes are computed once per body and process, and kept on disk
between runs (issue 20); a mesh changed on disk is read again.

Expected values are independent of the code: the smallest ellipsoid around a box has semi-axes
``sqrt(3)`` times the half sizes (by symmetry its centre and axes are the box's, and the volume
of ``x^2/a^2 + y^2/b^2 + z^2/c^2 <= 1`` through the corner ``(h1, h2, h3)`` is least when
``h_i^2/a_i^2 = 1/3``), and a fresh computation after :func:`clear_cache` is the reference for
the cached one.
"""

from __future__ import annotations

import math
import os
import shutil

import numpy as np
import pytest
import trimesh

import dynsimp
from dynsimp.io import geometry
from dynsimp.io.envelope_cache import cache_dir
from dynsimp.io.geometry import clear_cache, collision_envelopes
from dynsimp.synthesis.envelopes import link_envelopes
from robot_data import erd_path

URDF = """<robot name="boxy">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="arm">
    <collision><geometry><mesh filename="{mesh}"/></geometry></collision>
    <inertial><origin xyz="0.1 0 0"/><mass value="1"/>
      <inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>"""


@pytest.fixture(autouse=True)
def fresh_cache(tmp_path, monkeypatch):
    """Empty caches, in memory and on disk (a folder of this test's own)."""
    monkeypatch.setenv("DYNSIMP_CACHE_DIR", str(tmp_path / "cache"))
    clear_cache()
    yield
    clear_cache()


@pytest.fixture
def loads(monkeypatch):
    """The meshes trimesh is asked to read."""
    calls = []
    real = trimesh.load

    def counted(*args, **kwargs):
        calls.append(kwargs.get("file_type"))
        return real(*args, **kwargs)

    monkeypatch.setattr(trimesh, "load", counted)
    return calls


def _write_box(path, extents) -> None:
    path.write_bytes(trimesh.creation.box(extents=extents).export(file_type="stl"))


def _boxy(tmp_path, extents=(0.2, 0.1, 0.05)):
    mesh = tmp_path / "part.stl"
    _write_box(mesh, extents)
    (tmp_path / "r.urdf").write_text(URDF.format(mesh=mesh))
    return mesh, dynsimp.load(tmp_path / "r.urdf")


def test_a_box_mesh_gives_the_smallest_ellipsoid_around_it(tmp_path):
    _, robot = _boxy(tmp_path)
    env = collision_envelopes(robot)[0]
    assert sorted(env.size) == pytest.approx(sorted(math.sqrt(3) / 2 * np.array([0.2, 0.1, 0.05])), rel=1e-3)


def test_the_second_computation_reads_no_mesh_and_equals_a_fresh_one(tmp_path, loads):
    _, robot = _boxy(tmp_path)
    first = collision_envelopes(robot)
    assert loads == ["stl"]
    again = link_envelopes(robot)  # the synthesis's way in: the same body, not read again
    assert loads == ["stl"] and again[0] == first[0]
    clear_cache()  # a new process: the envelope is read from disk, not computed
    assert collision_envelopes(robot) == first and loads == ["stl"]
    shutil.rmtree(cache_dir())
    clear_cache()
    fresh = collision_envelopes(robot)
    assert len(loads) == 2 and fresh == first


def test_a_mesh_rewritten_on_disk_is_read_again(tmp_path, loads):
    mesh, robot = _boxy(tmp_path)
    small = collision_envelopes(robot)[0]
    stamp = os.stat(mesh).st_mtime_ns
    _write_box(mesh, (0.4, 0.1, 0.05))  # same size of file, other contents
    os.utime(mesh, ns=(stamp + 1_000_000, stamp + 1_000_000))  # a later time stamp, even on a coarse clock
    clear_cache()  # and in a new process: the disk has the old contents' envelope, under another name
    big = collision_envelopes(robot)[0]
    assert len(loads) == 2
    assert sorted(big.size) == pytest.approx(sorted(math.sqrt(3) / 2 * np.array([0.4, 0.1, 0.05])), rel=1e-3)
    assert big != small


def test_the_same_mesh_under_another_name_is_not_read_again(tmp_path, loads):
    # found by its bytes
    mesh, robot = _boxy(tmp_path)
    first = collision_envelopes(robot)[0]
    copy = tmp_path / "copy.stl"
    copy.write_bytes(mesh.read_bytes())
    (tmp_path / "c.urdf").write_text(URDF.format(mesh=copy))
    assert collision_envelopes(dynsimp.load(tmp_path / "c.urdf"))[0] == first and loads == ["stl"]


def test_the_cache_is_bounded(tmp_path, monkeypatch):
    monkeypatch.setattr(geometry, "CACHE_SIZE", 2)
    for k in range(4):
        folder = tmp_path / str(k)
        folder.mkdir()
        _boxy(folder, (0.1 + 0.01 * k, 0.1, 0.1))
        collision_envelopes(dynsimp.load(folder / "r.urdf"))
    assert len(geometry._HULLS) <= 2 and len(geometry._BOUNDS) <= 2


def test_panda_envelopes_cached_equal_fresh():
    robot = dynsimp.load(erd_path("panda_description/urdf/panda.urdf"), tip="panda_link7")
    first = collision_envelopes(robot)
    assert collision_envelopes(robot) == first
    clear_cache()
    assert collision_envelopes(robot) == first


def test_a_damaged_stored_envelope_is_computed_again(tmp_path, loads):
    _, robot = _boxy(tmp_path)
    first = collision_envelopes(robot)[0]
    (stored,) = cache_dir().glob("*.json")
    stored.write_text('{"kind": "ellipsoid", "size": [1, 2], "origin": {}}')  # not an envelope
    clear_cache()
    assert collision_envelopes(robot)[0] == first and len(loads) == 2


def test_no_cache_on_disk_when_turned_off(tmp_path, monkeypatch, loads):
    monkeypatch.setenv("DYNSIMP_CACHE_DIR", "off")
    _, robot = _boxy(tmp_path)
    first = collision_envelopes(robot)[0]
    clear_cache()
    assert collision_envelopes(robot)[0] == first and len(loads) == 2
    assert not (tmp_path / "cache").exists()
