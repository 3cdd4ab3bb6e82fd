"""The atlas's programs built for Clarabel directly (:mod:`dynsimp.atlas.conic`) give the
verdicts of ``simplify`` with cvxpy's modelling of the same programs (the independent
construction), on 2-joint arms of the atlas whose verdicts take each path of ``simplify``."""

from __future__ import annotations

import numpy as np
import pytest

from dynsimp.atlas.space import Architecture
from dynsimp.atlas.task import Settings, build_robot


@pytest.mark.parametrize(
    ("code", "goal", "freedom", "keep"),
    [
        ("R+ R0a", "decoupled", "redistribute", 0.0),  # feasible: the nearest design, re-linearized
        ("R+ R0a", "invariant,balanced", "redistribute", 0.5),  # infeasible: the limit that binds, culprits
        ("R+a R0a", "invariant", "redistribute", 0.5),  # only the envelopes: the growth program
        ("R+a R0a", "balanced", "counterweights", 0.5),  # the growth of a counterweight's envelope
        ("R+ R0ad", "balanced", "counterweights", 0.5),  # infeasible by the convex program
        ("R0a R0a", "decoupled", "counterweights", 0.5),  # structural: the counterweights' certificate
    ],
)
def test_direct_programs_give_the_verdicts_of_simplify(code, goal, freedom, keep):
    """``dynsimp.atlas.conic`` builds every program of a ``simplify`` call without cvxpy: the
    verdict, its reason and certificate, and the design must be those of the cvxpy-modelled
    programs (the independent construction: cvxpy's canonicalization of ``solve_design``)."""
    from dynsimp import simplify
    from dynsimp.atlas.conic import solve_direct
    from dynsimp.synthesis import program

    robot = build_robot(Architecture.parse(code), Settings(keep=keep))
    built = []

    def counted(*args):
        design = solve_direct(*args)
        built.append(design is not None)
        return design

    options = dict(freedom=freedom, configurations=300, keep=keep, fixes=False)
    token = program.DIRECT.set(None)  # every program modelled by cvxpy
    try:
        modelled = simplify(robot, goal, **options)
    finally:
        program.DIRECT.reset(token)
    token = program.DIRECT.set(counted)  # the default builder, counted
    try:
        direct = simplify(robot, goal, **options)
    finally:
        program.DIRECT.reset(token)
    assert built and all(built)  # every program was built directly (counterweights' box bound too)
    for name in ("feasible", "structural", "certified", "certificate", "reason", "blamed"):
        assert getattr(direct, name) == getattr(modelled, name), name
    growth = [(direct.envelope_growth or {}).get("links", []), (modelled.envelope_growth or {}).get("links", [])]
    assert [r["link"] for r in growth[0]] == [r["link"] for r in growth[1]]
    assert [r["scale"] for r in growth[0]] == pytest.approx([r["scale"] for r in growth[1]], rel=1e-5)
    assert (direct.modified is None) == (modelled.modified is None)
    if modelled.modified is not None:
        a, b = (
            np.array([[lk.inertial.mass, *lk.inertial.com, *lk.inertial.inertia] for lk in r.modified.links])
            for r in (direct, modelled)
        )
        assert np.abs(a - b).max() <= 1e-6 * np.abs(b).max()
        assert direct.added_mass == pytest.approx(modelled.added_mass, rel=1e-6, abs=1e-9)
