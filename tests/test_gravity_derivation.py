"""The gravity-only derivation (issue 20): the same gravity polynomials as the full one, without
the GIM, and the same balanced-goal conditions and alternatives.

The reference is the full composite-body derivation (:func:`dynsimp.analysis.derive.derive`,
itself checked against Pinocchio in ``test_analysis``): a second route that carries the composite
inertias, where the gravity-only one carries masses and first moments only.
"""

from __future__ import annotations

import numpy as np
import pytest

from dynsimp import models
from dynsimp.analysis import analyze, analyze_gravity
from dynsimp.analysis.derive import derive, derive_gravity
from dynsimp.analysis.parameters import resolve_symbolic
from dynsimp.model import Inertial
from dynsimp.synthesis.conditions import element_conditions, goal_alternatives
from dynsimp.synthesis.requirements import Goal
from random_robots import random_robot


def _arms():
    rng = np.random.default_rng(20)
    return [models.saha3(), models.puma560(), random_robot(rng, 4, "standard"), random_robot(rng, 3, "urdf")]


@pytest.mark.parametrize("arm", _arms(), ids=lambda a: a.name)
@pytest.mark.parametrize("symbolic", ["all", "inertial", None])
def test_gravity_polynomials_and_diagonal_bound(arm, symbolic):
    names = resolve_symbolic(arm, symbolic)
    full, gravity = derive(arm, names), derive_gravity(arm, names)
    assert gravity.gim == {}
    assert gravity.gravity == full.gravity
    assert gravity.composite_mass == full.composite_mass
    # the bound behind the tolerance scale is one: never below the diagonal element's size
    sizes = [full.algebra.size(full.gim[(i, i)]) for i in range(arm.dof)]
    assert all(b >= s for b, s in zip(gravity.diagonal_bound, sizes, strict=True))
    # and the classified torques are those of the full analysis
    fast, slow = analyze_gravity(arm, symbolic), analyze(arm, symbolic)
    for a, b in zip(fast.gravity, slow.gravity, strict=True):
        assert (a.polynomial, a.classification, a.depends_on) == (b.polynomial, b.classification, b.depends_on)


@pytest.mark.parametrize("arm", [models.saha3(), models.puma560(), models.planar2r()], ids=lambda a: a.name)
def test_balanced_alternatives_and_conditions_are_the_full_derivations(arm):
    goal = Goal.parse("balanced")

    def texts(options):
        return [[(c.text, c.kind, c.source) for c in option] for option in options]

    assert texts(goal_alternatives(arm, goal, analyze_gravity(arm, "all"))) == texts(
        goal_alternatives(arm, goal, analyze(arm, "all")))
    fast = element_conditions(arm, goal, analyze_gravity(arm, "inertial"))
    slow = element_conditions(arm, goal, analyze(arm, "inertial"))
    assert {k: [c.text for c in v] for k, v in fast.items()} == {k: [c.text for c in v] for k, v in slow.items()}


def test_a_term_at_the_tolerance_falls_back_to_the_full_analysis():
    # a mass centre 1e-13 m off the plane: a gravity term far below the tolerance, which only
    # the exact scale may drop -- the full analysis decides, and agrees with itself
    arm = models.planar2r()
    link = arm.links[1]
    com = (link.inertial.com[0], 1e-13, link.inertial.com[2])
    inertial = Inertial(link.inertial.mass, com, link.inertial.inertia)
    arm = arm.replace(links=(arm.links[0], link.__class__(link.name, inertial)))
    fast, slow = analyze_gravity(arm), analyze(arm)
    assert fast.gim  # derived in full
    assert slow.gravity[0].residual > 0  # the term is there, and dropped
    assert [g.polynomial for g in fast.gravity] == [g.polynomial for g in slow.gravity]
