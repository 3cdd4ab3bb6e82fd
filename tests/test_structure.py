"""The kinematic fast path (dynsimp.synthesis.structure) and the objectives of the program.

* Every goal the kinematics rules out must also be infeasible for the whole convex program,
  solved here on its own (the program is the authority; the fast path only gets there sooner).
* The kinematic fact each reason states is checked with Pinocchio's forward kinematics.
* Objectives: designs are written to URDF and measured by Pinocchio; the ``mass`` objective is
  compared with other feasible counterweight designs (the ``nearest`` one, and ones with a bound
  on the added mass).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from dynsimp import models
from dynsimp.model import DHRow, Inertial, Joint, Link, Robot, check_robot
from dynsimp.synthesis.program import solve_design
from dynsimp.synthesis.requirements import Goal, requirements
from dynsimp.synthesis.structure import obstacles
from no_envelopes import simplify
from pin_reference import pin_model
from random_robots import random_inertial

CONF = 500
pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


def _twisted_rrr() -> Robot:
    rng = np.random.default_rng(9)
    rows = (DHRow(0.0, math.pi / 2, 0.3, 0.0), DHRow(0.4, 0.6, 0.0, 0.0), DHRow(0.3, 0.0, 0.0, 0.0))
    return check_robot(
        Robot(
            "rrr_twisted",
            tuple(Joint(f"j{k + 1}", "revolute", dh=r) for k, r in enumerate(rows)),
            tuple(Link(f"l{k + 1}", random_inertial(rng)) for k in range(3)),
            convention="standard",
        )
    )


CASES = [
    (models.planar2r, "decoupled"),
    (models.saha3, "decoupled"),
    (_twisted_rrr, "invariant"),
    (_twisted_rrr, "decoupled"),
]


@pytest.mark.parametrize(("make", "goal"), CASES)
def test_kinematic_verdict_agrees_with_the_whole_program(make, goal):
    arm = make()
    result = simplify(arm, goal, configurations=CONF)
    assert result.structural and result.certified and not result.feasible
    # the whole program, every requirement together, has no realizable design either
    assert not solve_design(arm, requirements(arm, Goal.parse(goal))).feasible
    data = result.to_dict()
    assert data["structural"] is True and data["certified"] is True and data["conditions"] is None


@pytest.mark.parametrize(("make", "goal"), [(models.saha3, "invariant"), (models.planar2r, "invariant"),
                                            (models.puma560, "balanced")])
def test_feasible_goals_are_not_called_impossible(make, goal):
    arm = make()
    assert obstacles(arm, requirements(arm, Goal.parse(goal))) == []
    result = simplify(arm, goal, configurations=CONF)
    assert result.feasible and not result.structural and result.certified


def test_puma_wrist_reason_is_true_and_no_certify_skips_the_program():
    arm = models.puma560()
    result = simplify(arm, "invariant", configurations=CONF)
    assert result.structural and result.certified and not result.feasible
    assert "i_64" in result.blamed[0] and "joints 4 and 6 changes with joint(s) 5" in result.reason
    # Pinocchio: the angle between the axes of joints 4 and 6 moves with q5 alone
    model = pin_model(arm)
    data = model.createData()
    _, axis4, _ = arm.placements[3]
    _, axis6, _ = arm.placements[5]
    cosines = []
    for q5 in np.linspace(-1.5, 1.5, 7):
        q = np.array([0.3, -0.2, 0.4, 0.1, q5, 0.2])
        pin.forwardKinematics(model, data, q)
        e4 = data.oMi[4].rotation @ np.asarray(axis4, dtype=float)
        e6 = data.oMi[6].rotation @ np.asarray(axis6, dtype=float)
        cosines.append(e4 @ e6 / np.linalg.norm(axis4) / np.linalg.norm(axis6))
    assert np.ptp(cosines) > 0.5
    quick = simplify(arm, "invariant", configurations=CONF, certify=False)
    assert quick.structural and not quick.certified and quick.reason == result.reason


def test_massless_tail_is_not_an_obstacle():
    # the twisted arm with a massless last link: i_31 = 0 trivially, no kinematic obstacle for it
    arm = _twisted_rrr()
    links = (*arm.links[:2], Link("l3", Inertial(0.0, (0.0, 0.0, 0.0), (0.0,) * 6)))
    tail = check_robot(Robot(arm.name, arm.joints, links, convention="standard"))
    labels = [r.label for r, _ in obstacles(tail, requirements(tail, Goal.parse("invariant")))]
    assert not any(label.startswith("i_3") for label in labels)


# ---------------------------------------------------------------------------------------------
# objectives and the added-mass bound


def _pin_gim_diagonal(path, arm, count=200) -> np.ndarray:
    model = pin.buildModelFromUrdf(str(path))
    model.armature = np.array([j.armature for j in arm.joints])
    data = model.createData()
    rng = np.random.default_rng(4)
    out = []
    for _ in range(count):
        q = rng.uniform(-math.pi, math.pi, arm.dof)
        out.append(np.diag(pin.crba(model, data, q)).copy())
    return np.array(out)


def test_inertia_objective_gives_a_smaller_constant_gim(tmp_path):
    arm = models.saha3()
    diagonals = {}
    for objective in ("nearest", "inertia"):
        result = simplify(arm, "invariant", objective=objective, configurations=CONF)
        assert result.feasible
        path = tmp_path / f"{objective}.urdf"
        result.save(path)
        diagonal = _pin_gim_diagonal(path, arm)
        assert np.ptp(diagonal, axis=0).max() < 1e-8 * diagonal.max()  # still invariant, by Pinocchio
        diagonals[objective] = diagonal.max()
    assert diagonals["inertia"] <= diagonals["nearest"] * (1 + 1e-6)
    assert diagonals["inertia"] < 0.99 * diagonals["nearest"]  # and here it is really smaller


def test_mass_objective_and_bound():
    arm = models.puma560()
    least = simplify(arm, "balanced", freedom="counterweights", objective="mass", configurations=CONF)
    other = simplify(arm, "balanced", freedom="counterweights", objective="nearest", configurations=CONF)
    assert least.feasible and other.feasible
    assert least.added_mass <= other.added_mass * (1 + 1e-6)
    # a bound a little above the least added mass: feasible and met; below it: infeasible
    bounded = simplify(arm, "balanced", freedom="counterweights", max_added_mass=1.05 * least.added_mass,
                       objective="nearest", configurations=CONF)
    assert bounded.feasible and least.added_mass * (1 - 1e-6) <= bounded.added_mass <= 1.05 * least.added_mass + 1e-9
    too_little = simplify(arm, "balanced", freedom="counterweights", max_added_mass=0.9 * least.added_mass,
                          configurations=CONF)
    assert not too_little.feasible


def test_bad_objective():
    with pytest.raises(ValueError, match="objective"):
        simplify(models.planar2r(), "invariant", objective="fastest")
    with pytest.raises(ValueError, match="counterweights or free"):
        simplify(models.planar2r(), "balanced", objective="mass")


def test_kept_links_obstacle_is_true(tmp_path):
    # saha3, goal on joints 1-2: link 3 is kept, and i_11 depends on q3 through link 3 alone
    arm = models.saha3()
    result = simplify(arm, "invariant", joints="1-2", configurations=CONF)
    assert not result.feasible and result.structural and "i_11" in " ".join(result.blamed)
    assert "kept" in result.reason and "no solution with the kept data" in result.certificate
    # Pinocchio: with links 1 and 2 replaced by random bodies, i_11 still moves with q3 alone
    rng = np.random.default_rng(8)
    for _ in range(3):
        links = (*(Link(lk.name, random_inertial(rng)) for lk in arm.links[:2]), arm.links[2])
        other = check_robot(Robot(arm.name, arm.joints, links, convention=arm.convention))
        model = pin_model(other)
        data = model.createData()
        values = [pin.crba(model, data, np.array([0.3, 0.5, q3]))[0, 0] for q3 in (-1.0, 0.0, 1.0)]
        assert np.ptp(values) > 1e-4
