"""The design atlas (issue 18): the space and its equivalences, the 2-joint atlas on a local Dask
cluster checked by Pinocchio and by closed forms derived here, kill-and-resume, a dying worker.

Independent references: Pinocchio (CRBA, generalized gravity) on the robots the atlas builds and
on the designs it stores; the two-revolute-joint GIM element written out from the kinetic energy.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from dynsimp.atlas.atlas import run_atlas
from dynsimp.atlas.space import Architecture, all_architectures, enumerate_space
from dynsimp.atlas.store import Store
from dynsimp.atlas.task import Settings, build_robot, link_ends
from dynsimp.model import Inertial
from pin_reference import pin_model

ROOT = Path(__file__).resolve().parents[1]
# a small, fast atlas: the verification on fewer states (the answers are the same polynomials)
QUICK = dict(freedoms=("redistribute",), configurations=300)


# ---------------------------------------------------------------------------------------------
# the space: equivalence removal against a brute force


def _grid(robot, arch: Architecture) -> np.ndarray:
    """Joint values on which two equivalent arms must show the same dynamics: revolute angles
    ``pi/8 + k pi/4`` (a set that negation and quarter turns map onto itself), prismatic
    positions symmetric about the joint's point; a prismatic offset is part of the position."""
    axes = []
    for joint in robot.joints:
        if joint.is_revolute:
            axes.append(np.pi / 8 + np.arange(8) * np.pi / 4)
        else:
            half = joint.limits.upper
            axes.append(np.array([-0.8, -0.3, 0.3, 0.8]) * half - joint.dh.b)
    return np.array(list(itertools.product(*axes)))


def _fingerprint(arch: Architecture, settings: Settings) -> np.ndarray:
    """Per feature, its sorted values over the grid, by Pinocchio: ``i_jj``, ``|i_jk|`` and
    ``|g_j|``. A change of joint signs and offsets maps the grid onto itself and multiplies
    ``M`` by ``S = diag(+-1)`` on both sides and ``g`` by ``S``, so two descriptions of one arm
    give the same fingerprint."""
    robot = build_robot(arch, settings)
    model = pin_model(robot)
    data = model.createData()
    rows = []
    for q in _grid(robot, arch):
        M = pin.crba(model, data, q)
        g = pin.computeGeneralizedGravity(model, data, q)
        rows.append([*np.diag(M), *np.abs(M[np.triu_indices(len(q), 1)]), *np.abs(g)])
    return np.sort(np.array(rows), axis=0)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.allclose(a, b, rtol=1e-9, atol=1e-10)


def test_two_joint_equivalence_classes_match_a_brute_force():
    settings = Settings()
    space = enumerate_space(2)
    assert space.total == 24**2 and sum(space.members.values()) == space.total
    prints = {}
    for arch in all_architectures(2):
        prints[arch.code] = _fingerprint(arch, settings)
    canon = {a.code: a.canonical().code for a in all_architectures(2)}
    # sound: every architecture has the dynamics of the one that stands for it
    for code, rep in canon.items():
        assert _same(prints[code], prints[rep]), (code, rep)
    # complete: the brute force tells the canonical ones apart, but for one coincidence of the
    # dynamics (not of the arms): a last link symmetric about its own revolute axis (a_2 = 0)
    # behind a prismatic joint, which only translates it, has the same dynamics whatever the
    # direction of that axis (the twist alpha_1)
    same = [
        (a.code, b.code)
        for a, b in itertools.combinations(space.canonical, 2)
        if _same(prints[a.code], prints[b.code])
    ]
    for a, b in same:
        x, y = Architecture.parse(a).joints, Architecture.parse(b).joints
        assert x[0].type == y[0].type == "P" and x[1] == y[1] and x[1].type == "R" and x[1].a == 0, (a, b)
        assert (x[0].a, x[0].b) == (y[0].a, y[0].b) and x[0].twist != y[0].twist
    assert len(same) == 4 and len(space.canonical) == 48


def test_three_joint_equivalences_on_a_sample():
    settings = Settings()
    space = enumerate_space(3)
    assert (space.total, len(space.canonical)) == (13_824, 600)
    rng = np.random.default_rng(3)
    archs = list(all_architectures(3))
    for i in rng.choice(len(archs), 60, replace=False):
        arch = archs[i]
        rep = arch.canonical()
        assert _same(_fingerprint(arch, settings), _fingerprint(rep, settings)), (
            arch.code,
            rep.code,
        )
    # and distinct canonical architectures are told apart
    picks = rng.choice(len(space.canonical), (15, 2), replace=False)
    for i, j in picks:
        a, b = space.canonical[i], space.canonical[j]
        assert not _same(_fingerprint(a, settings), _fingerprint(b, settings)), (a.code, b.code)


def test_the_mass_model_and_envelopes():
    settings = Settings()
    arch = Architecture.parse("R+a R0ad")
    robot = build_robot(arch, settings)
    length = settings.reach / 3  # a1, a2, b2 non-zero
    assert robot.joints[0].dh.a == pytest.approx(length) and robot.joints[1].dh.b == pytest.approx(length)
    tube2 = math.hypot(length, length)  # straight from the point of joint 2 to that of joint 3
    assert robot.links[1].inertial.mass == pytest.approx(settings.motor + settings.tube * tube2)
    for k, link in enumerate(robot.links):
        start, end, _ = link_ends(arch, settings, k)
        env = link.envelope
        assert env.kind == "cylinder" and env.size[0] == pytest.approx(0.1 * settings.reach)
        points = start + np.linspace(0, 1, 11)[:, None] * (end - start)
        assert env.contains(points).all()


# ---------------------------------------------------------------------------------------------
# the 2-joint atlas on a local cluster of 2 workers


@pytest.fixture(scope="module")
def cluster():
    """One local cluster of 2 worker processes for the module (a worker's first task loads the
    compiled engine: tens of seconds on a busy machine)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


@pytest.fixture(scope="module")
def atlas2(tmp_path_factory, cluster):
    out = tmp_path_factory.mktemp("atlas") / "atlas2.duckdb"
    # keep=0: free redistribution, the question the classical results answer (structure kept is
    # a design limit, not kinematics)
    settings = Settings(goals=("invariant", "decoupled", "balanced"), keep=0.0, **QUICK)
    summary = run_atlas(2, settings, out, scheduler=cluster.scheduler_address, progress=False)
    return out, settings, summary


def _rows(out, sql):
    with Store(out, read_only=True) as db:
        cur = db.con.execute(sql)
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur.fetchall()]


def test_atlas2_is_complete(atlas2):
    out, settings, summary = atlas2
    assert summary["canonical"] == 48 and summary["computed"] == 48 and summary["failed"] == 0
    results = _rows(out, "SELECT * FROM results")
    assert len(results) == 48 * len(settings.goals) * len(settings.freedoms)
    assert sum(r["members"] for r in _rows(out, "SELECT members FROM architectures")) == 576
    for r in results:  # every infeasible has its certificate and its reason
        assert r["feasible"] or (r["certificate"] and r["reason"]), r


def _design_model(row, settings):
    arch = Architecture.parse(row["code"])
    robot = build_robot(arch, settings)
    design = json.loads(row["design"])
    robot = robot.with_inertials([Inertial(d["mass"], tuple(d["com"]), tuple(d["inertia"])) for d in design])
    return robot, pin_model(robot)


def test_atlas2_feasible_designs_rechecked_by_pinocchio(atlas2):
    out, settings, _ = atlas2
    feasible = _rows(out, "SELECT * FROM results WHERE feasible ORDER BY code, goal")
    assert feasible
    rng = np.random.default_rng(0)
    for row in [feasible[i] for i in rng.choice(len(feasible), min(25, len(feasible)), replace=False)]:
        robot, model = _design_model(row, settings)
        data = model.createData()
        Q = rng.uniform(-np.pi, np.pi, (40, 2))
        for k, joint in enumerate(robot.joints):
            if not joint.is_revolute:
                Q[:, k] = rng.uniform(joint.limits.lower, joint.limits.upper, 40)
        Ms = np.array([pin.crba(model, data, q) for q in Q])
        Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
        gs = np.array([pin.computeGeneralizedGravity(model, data, q) for q in Q])
        scale = np.abs(Ms).max()
        if row["goal"] == "decoupled":
            assert np.ptp(Ms, axis=0).max() < 1e-6 * scale, row["code"]  # constant
            assert abs(Ms[:, 1, 0]).max() < 1e-6 * scale, row["code"]  # diagonal
        if row["goal"] == "balanced":
            weight = 9.81 * sum(lk.inertial.mass for lk in robot.links) * settings.reach
            assert abs(gs).max() < 1e-6 * weight, row["code"]


def _m21_closed_form(robot, q):
    """``i_21`` of a two-revolute arm from its kinetic energy (link 1 does not move with joint 2):
    ``e2 . I_c e1 + m (e2 x r2) . (e1 x r1)``, ``r_k`` from a point of axis ``k`` to the mass
    centre of link 2, ``I_c`` its inertia about that centre, all in world coordinates."""
    pre1, _, post1 = robot.placements[0]
    pre2, _, post2 = robot.placements[1]

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])

    frame1 = pre1 @ rz(q[0]) @ post1
    axis2 = frame1 @ pre2
    frame2 = axis2 @ rz(q[1]) @ post2
    e1, p1 = pre1[:3, 2], pre1[:3, 3]
    e2, p2 = axis2[:3, 2], axis2[:3, 3]
    link = robot.links[1].inertial
    c = frame2[:3, :3] @ np.asarray(link.com) + frame2[:3, 3]
    Ic = frame2[:3, :3] @ link.tensor @ frame2[:3, :3].T
    m = link.mass
    m21 = float(e2 @ Ic @ e1 + m * np.cross(e2, c - p2) @ np.cross(e1, c - p1))
    return m21, e1, e2, frame1[:3, 3], c, Ic, m  # frame 1's origin: axis 2 at the common normal


def test_classical_parallel_revolute_axes_never_decouple(atlas2):
    """With ``e1 = e2 = e``: ``i_21 = J_2 + m (e x r2) . (e x d)``, ``J_2`` the moment of inertia
    of link 2 about axis 2 and ``d`` between the axes; the second term is a sinusoid of ``q2``
    (``r2`` turns about ``e``), so ``i_21 = 0`` for every ``q2`` needs ``J_2 = 0``: all the mass
    of link 2 on a line, which no body of bounded density is."""
    out, settings, _ = atlas2
    parallel = [r for r in _rows(out, "SELECT * FROM results WHERE goal = 'decoupled'") if _parallel_rr(r["code"])]
    assert len(parallel) == 8  # R0 then R0: link 1 length, joint-2 length and offset
    rng = np.random.default_rng(1)
    for r in parallel:
        robot = build_robot(Architecture.parse(r["code"]), settings)
        model, qs = pin_model(robot), rng.uniform(-np.pi, np.pi, (8, 2))
        data = model.createData()
        for q in qs:
            m21, e1, e2, p2, c, Ic, m = _m21_closed_form(robot, q)
            assert np.allclose(e1, e2)
            assert m21 == pytest.approx(pin.crba(model, data, q)[0, 1], rel=1e-9, abs=1e-12)
            r2 = c - p2
            j2 = e2 @ Ic @ e2 + m * np.cross(e2, r2) @ np.cross(e2, r2)  # about axis 2: > 0
            assert j2 > 0
        assert not r["feasible"] and r["structural"], r["code"]


def _parallel_rr(code: str) -> bool:
    arch = Architecture.parse(code)
    return all(j.type == "R" for j in arch.joints) and arch.joints[0].twist == 0


def test_classical_perpendicular_revolute_axes_decouple(atlas2):
    """With ``e1 . e2 = 0`` and a common normal ``d`` (``d . e2 = 0``; zero when the axes meet):
    ``(e2 x r2) . (e1 x d) = (e2.e1)(r2.d) - (e2.d)(r2.e1) = 0``, so ``i_21 = e2 . I_P e1`` with
    ``I_P`` the inertia of link 2 about the point ``P`` of axis 2 on the normal (``r2 - (c - P)``
    is along ``e2`` and ``r1 - (c - P)`` across ``e2``). ``e1`` turns about
    ``e2`` with ``q2``: ``i_21 = 0`` for all ``q2`` iff ``e2`` is a principal axis of ``I_P``,
    and with it ``i_11 = J_1 + e1 . I_P e1 + m |n|^2 + 2 m (c - P) . n`` (``n`` the normal from
    axis 1 to ``P``) is constant iff the two other principal moments are equal and, when the
    axes do not meet, the mass centre is on axis 2: a link 2 whose mass is symmetric about its
    axis. Such bodies exist, so the atlas must say feasible, with a design that is one of them."""
    out, settings, _ = atlas2
    rows = _rows(out, "SELECT * FROM results WHERE goal = 'decoupled'")
    perpendicular = [r for r in rows if _perpendicular_rr(r["code"])]
    assert len(perpendicular) == 8
    rng = np.random.default_rng(2)
    for r in perpendicular:
        assert r["feasible"], (r["code"], r["reason"])
        robot, _ = _design_model(r, settings)
        for q in rng.uniform(-np.pi, np.pi, (5, 2)):
            m21, e1, e2, foot, c, Ic, m = _m21_closed_form(robot, q)
            assert abs(e1 @ e2) < 1e-12
            d = c - foot  # inertia of link 2 about P (on axis 2): the parallel-axis theorem
            I_p = Ic + m * ((d @ d) * np.eye(3) - np.outer(d, d))
            assert abs(m21 - e2 @ I_p @ e1) < 1e-9 * np.abs(I_p).max()
            # the design: e2 principal and the transverse moments equal
            w = I_p @ e2
            assert np.linalg.norm(w - (e2 @ w) * e2) < 1e-6 * np.abs(I_p).max()
            t1 = np.cross(e2, e1)
            assert abs(e1 @ I_p @ e1 - t1 @ I_p @ t1) < 1e-6 * np.abs(I_p).max()
            # axes apart (a common normal n from axis 1 to P): i_11 = J_1 + e1.I_P e1 + m |n|^2
            # + 2 m (c - P).n, and (c - P) turns about e2 with q2, so the centre is on axis 2
            if robot.joints[0].dh.a > 0:
                assert np.linalg.norm(np.cross(e2, d)) < 1e-6 * settings.reach, r["code"]


def _perpendicular_rr(code: str) -> bool:
    arch = Architecture.parse(code)
    return all(j.type == "R" for j in arch.joints) and arch.joints[0].twist != 0


def _two_joint_class(code: str, goal: str) -> str:
    """What the mechanics says of a 2-joint architecture (docs/atlas.md, "Classical results"):
    ``never`` (no real body meets the goal), ``already`` (the atlas's arm meets it as built) or
    ``design`` (bodies that meet it exist, the atlas's arm is not one).

    Gravity is along axis 1. A prismatic joint moving along gravity carries the weight of what
    follows (``g_j = m g . e_j``); a vertical revolute axis, or a horizontal prismatic one, does
    no work against gravity. For two revolute joints: parallel axes never decouple (``i_21``
    holds ``J_2``), and are invariant iff link 2's mass centre is on axis 2 (or the axes
    coincide); perpendicular axes: invariant iff decoupled iff link 2's inertia about ``P`` is
    symmetric about axis 2, and its mass centre on axis 2 when the axes do not meet. A
    revolute-prismatic pair: ``i_11`` grows with ``q_2^2`` unless the stroke is along axis 1,
    which makes every element constant and ``i_21 = 0``. A prismatic-revolute pair: ``i_21 = m_2
    r_2 . (e_1 x e_2)``, zero iff the axes are parallel or link 2's mass centre is on axis 2.
    Two prismatic joints: ``i_21 = m_2 e_1 . e_2``. The atlas's link 2 is a tube from joint 2's
    point to joint 3's plus a ball at the far end: symmetric about axis 2, and its centre on it,
    exactly when ``a_2 = 0``."""
    j1, j2 = Architecture.parse(code).joints
    parallel, on_axis = j1.twist == 0, j2.a == 0
    if goal == "balanced":
        if j1.type == "P" or (j2.type == "P" and parallel):
            return "never"
        return "already" if parallel or j2.type == "P" or on_axis else "design"
    pair = j1.type + j2.type
    if pair == "RR" and parallel:
        if goal == "decoupled":
            return "never"
        return "already" if on_axis or j1.a == 0 else "design"
    if pair == "RP":
        return "already" if parallel else "never"
    if pair == "PP":
        return "never" if parallel and goal == "decoupled" else "already"
    return "already" if (pair == "PR" and parallel) or on_axis else "design"  # RR perpendicular, PR


def test_classical_two_joint_classes(atlas2):
    """Every 2-joint verdict against the class the mechanics gives it (:func:`_two_joint_class`):
    ``never`` is infeasible with a structural certificate, ``already`` is feasible with the arm
    unchanged, ``design`` feasible (free redistribution inside the envelopes) with a new body."""
    out, settings, _ = atlas2
    seen = set()
    for r in _rows(out, "SELECT * FROM results"):
        expected = _two_joint_class(r["code"], r["goal"])
        seen.add(expected)
        robot = build_robot(Architecture.parse(r["code"]), settings)
        if expected == "never":
            assert not r["feasible"] and r["structural"], (r["code"], r["goal"])
            continue
        assert r["feasible"], (r["code"], r["goal"], r["reason"])
        designed, _ = _design_model(r, settings)
        unchanged = all(
            np.allclose([a.mass, *a.com, *a.inertia], [b.mass, *b.com, *b.inertia], rtol=1e-12, atol=0)
            for a, b in ((x.inertial, y.inertial) for x, y in zip(robot.links, designed.links, strict=True))
        )
        assert unchanged == (expected == "already"), (r["code"], r["goal"])
    assert seen == {"never", "already", "design"}


def test_classical_parallel_revolute_axes_invariant_with_the_centre_on_axis_2(atlas2):
    """With ``e1 = e2 = e``, ``i_21 = J_2 + m (e x r2) . (e x d)`` is constant in ``q2`` iff link
    2's mass centre is on axis 2 (``e x r2 = 0``) or the axes coincide (``d = 0``); then
    ``i_11 = J_1 + e . I_c e + m |e x r1|^2`` is constant too. The invariant designs must be such
    bodies, and Pinocchio must find their GIM constant."""
    out, settings, _ = atlas2
    rows = [r for r in _rows(out, "SELECT * FROM results WHERE goal = 'invariant'") if _parallel_rr(r["code"])]
    rng = np.random.default_rng(4)
    for r in rows:
        assert r["feasible"], r["code"]
        robot, model = _design_model(r, settings)
        data = model.createData()
        Ms = []
        for q in rng.uniform(-np.pi, np.pi, (6, 2)):
            _, _, e2, p2, c, _, _ = _m21_closed_form(robot, q)
            if robot.joints[0].dh.a > 0:  # axes apart: the centre on axis 2
                assert np.linalg.norm(np.cross(e2, c - p2)) < 1e-6 * settings.reach, r["code"]
            M = pin.crba(model, data, q)
            Ms.append(np.triu(M) + np.triu(M, 1).T)
        assert np.ptp(np.array(Ms), axis=0).max() < 1e-6 * np.abs(Ms).max(), r["code"]


# ---------------------------------------------------------------------------------------------
# runs that stop: kill and resume, a dying worker


# a small atlas for the runs that stop: two revolute joints (16 architectures, enough that a kill
# after two lands midway), one goal
SMALL = ["--dof", "2", "--joints", "R", "--goals", "decoupled", "--freedoms", "redistribute", "--configurations", "300"]
SMALL_SETTINGS = Settings(goals=("decoupled",), **QUICK)
SMALL_TASKS = 16


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, cluster):
    """The small atlas computed in one run, during which one task kills its worker once: the run
    a dying worker must not disturb, and the database a killed-and-resumed run must equal."""
    tmp = tmp_path_factory.mktemp("uninterrupted")
    marker = tmp / "crash-once"
    marker.write_text("the task of R+ R0a kills its worker while this file exists\n")
    settings = Settings(goals=("decoupled",), **QUICK, crash_marker=str(marker), crash_code="R+ R0a")
    out = tmp / "whole.duckdb"
    summary = run_atlas(2, settings, out, joints="R", scheduler=cluster.scheduler_address, progress=False)
    return out, marker, summary


def _compare(a, b):
    with Store(a, read_only=True) as x, Store(b, read_only=True) as y:
        for table in ("architectures", "results", "failures"):
            assert x.rows(table) == y.rows(table), table


def test_a_worker_that_dies_is_survived(uninterrupted):
    out, marker, summary = uninterrupted
    assert not marker.exists()  # the worker did die
    assert summary["computed"] == SMALL_TASKS and summary["failed"] == 0, summary
    with Store(out) as db:
        assert "R+ R0a" in db.done()
        assert db.con.execute("SELECT count(*) FROM failures").fetchone()[0] == 0


def test_kill_and_resume_gives_the_uninterrupted_database(tmp_path, cluster, uninterrupted):
    from typer.testing import CliRunner

    from dynsimp.cli import app

    out = tmp_path / "killed.duckdb"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "dynsimp.cli", "atlas", *SMALL, "--out", str(out), "--scheduler",
         cluster.scheduler_address],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    done = 0
    for line in proc.stderr:  # one line per task, after its rows are committed
        done += line.startswith("atlas: ")
        if done >= 2:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    with Store(out) as db:
        partial = len(db.done())
    assert 2 <= partial < SMALL_TASKS, partial
    resumed = CliRunner().invoke(
        app, ["atlas", *SMALL, "--out", str(out), "--scheduler", cluster.scheduler_address, "--resume", "--json"]
    )
    assert resumed.exit_code == 0, resumed.output
    summary = json.loads(resumed.stdout)
    assert summary["already"] == partial and summary["computed"] == SMALL_TASKS - partial
    _compare(out, uninterrupted[0])
    # a second resume has nothing left to do; a resume needs the same settings; no overwriting
    again = run_atlas(2, SMALL_SETTINGS, out, joints="R", resume=True, local=False, progress=False)
    assert again["computed"] == 0
    other = CliRunner().invoke(app, ["atlas", *SMALL[:-1], "400", "--out", str(out), "--resume"])
    assert other.exit_code == 2 and other.stderr.startswith("dynsimp: error:") and "other settings" in other.stderr
    kept = CliRunner().invoke(app, ["atlas", *SMALL, "--keep", "0", "--out", str(out), "--resume"])
    assert kept.exit_code == 2 and "other settings" in kept.stderr  # --keep is one of the settings
    exists = CliRunner().invoke(app, ["atlas", *SMALL, "--out", str(out)])
    assert exists.exit_code == 2 and "--resume" in exists.stderr


# ---------------------------------------------------------------------------------------------
# show and the page


def test_show_ranks_feasible_designs_by_price(atlas2):
    from typer.testing import CliRunner

    from dynsimp.cli import app

    out, _, _ = atlas2
    shown = CliRunner().invoke(app, ["atlas", "show", str(out), "--goal", "decoupled", "--top", "5", "--json"])
    assert shown.exit_code == 0, shown.output
    rows = json.loads(shown.stdout)["ranked"]
    assert 0 < len(rows) <= 5 and all(r["goal"] == "decoupled" for r in rows)
    keys = [(r["added_mass"], r["peak_torque_sum"]) for r in rows]
    assert keys == sorted(keys)
    assert all(len(r["dh"]) == 2 for r in rows)
    missing = CliRunner().invoke(app, ["atlas", "show", str(out.with_name("none.duckdb"))])
    assert missing.exit_code == 2 and missing.stderr.startswith("dynsimp: error:")


def test_the_page_in_chromium(atlas2, tmp_path):
    from playwright.sync_api import sync_playwright

    from dynsimp.atlas.cli import write_page

    out, _, _ = atlas2
    page_file = tmp_path / "atlas.html"
    write_page(str(out), str(page_file), force=False)
    with pytest.raises(FileExistsError):
        write_page(str(out), str(page_file), force=False)
    chromium = os.environ.get("DYNSIMP_CHROMIUM", "/usr/bin/chromium")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        context = browser.new_context(offline=True)
        requests, errors = [], []
        page = context.new_page()
        page.on("request", lambda r: requests.append(r.url))
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(page_file.resolve().as_uri(), wait_until="load")
        with Store(out, read_only=True) as db:
            n = db.con.execute("SELECT count(*) FROM results").fetchone()[0]
            k = db.con.execute("SELECT count(*) FROM results WHERE goal = 'decoupled' AND feasible").fetchone()[0]
        assert page.locator("section.card").count() == n
        page.select_option("#goal", "decoupled")
        page.select_option("#verdict", "feasible")
        assert page.locator("section.card").count() == k
        box = page.locator("section.card svg").first.bounding_box()
        assert box and box["width"] > 0 and box["height"] > 0
        page.screenshot(path=str(tmp_path / "atlas.png"))
        browser.close()
    assert not errors and requests == [page_file.resolve().as_uri()]


def test_near_ranks_the_architectures_closest_to_an_arm(atlas2):
    import dynsimp
    from dynsimp.atlas.near import architecture_of, near_rows

    out, _, _ = atlas2
    arm = dynsimp.models.planar2r()  # two parallel revolute axes: never decoupled
    own, rows = near_rows(str(out), arm, "decoupled", 100)
    assert own.code == "R0a R0a" and rows and not any(r["is_model"] for r in rows)
    for r in rows:  # joint changes counted against every description of the arm
        other = Architecture.parse(r["code"])
        brute = min(sum(x != y for x, y in zip(m.joints, other.joints, strict=True)) for m in own.orbit())
        assert r["changes"] == brute >= 1
    keys = [(r["changes"], r["added_mass"], r["peak_torque_sum"]) for r in rows]
    assert keys == sorted(keys)
    # the seed arm, and the same with a2 = 0
    assert architecture_of(dynsimp.models.saha3()).code == "R+a R0a R0a"


@pytest.mark.parametrize(
    ("args", "said"),
    [
        (["--links", "tube:x"], "--links: tube must be a number"),
        (["--links", "motor:1"], "tube mass per metre is missing"),
        (["--goals", "fast"], "--goals: unknown goal fast"),
        (["--freedoms", "any"], "--freedoms: unknown any"),
        (["--dof", "0"], "--dof must be at least 1"),
        (["--joints", "Q"], "--joints: use R, P"),
        (["--reach", "-1"], "--reach must be a positive number"),
        (["--keep", "1.5"], "--keep: must be a fraction from 0 to 1"),
        (["--out", "/no/such/dir/a.duckdb"], "no such directory"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, said):
    from typer.testing import CliRunner

    from dynsimp.cli import app

    result = CliRunner().invoke(app, ["atlas", *args])
    assert result.exit_code == 2 and result.stderr.startswith("dynsimp: error:") and said in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_a_file_that_is_no_database(tmp_path):
    from typer.testing import CliRunner

    from dynsimp.cli import app

    bad = tmp_path / "notes.duckdb"
    bad.write_text("my notes\n")
    result = CliRunner().invoke(app, ["atlas", "show", str(bad)])
    assert result.exit_code == 2 and "not a valid DuckDB database" in result.stderr
    assert bad.read_text() == "my notes\n"


def test_keep_is_the_synthesis_default_and_reaches_the_task(monkeypatch):
    import dynsimp.atlas.atlas as atlas_module
    from dynsimp.atlas.cli import atlas_command
    from dynsimp.atlas.defaults import DEFAULT_KEEP
    from dynsimp.synthesis.limits import KEEP

    assert DEFAULT_KEEP == KEEP == Settings().keep
    seen = {}

    def capture(dof, settings, out, **_):
        seen["keep"] = settings.keep
        return {"total": 0, "normalized": 0, "canonical": 0, "already": 0, "computed": 0, "failed": 0, "seconds": 0}

    monkeypatch.setattr(atlas_module, "run_atlas", capture)
    atlas_command(1, "R", "invariant", "redistribute", "x.duckdb", None, 1, False, False, 1.0, None, "tube:1", None,
                  300, None, False, True, keep=0.25)
    assert seen["keep"] == 0.25
