"""One symbolic analysis per command, the obstacles' certificates without cvxpy, and start-up
that imports the solver stack only when a program is solved (issue 20).

The certificate built for Clarabel directly (:mod:`dynsimp.synthesis.certify`) is compared with
the program modelled through cvxpy (``solve_design(..., objective="feasibility")``), which is an
independent construction of the same feasibility problem, on requirements that are feasible and
infeasible alike, so a wrong LMI or a wrong equality shows as a disagreement.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from dynsimp import models
from dynsimp.cli import app
from dynsimp.synthesis import program, simplify
from dynsimp.synthesis.certify import confirm_infeasible
from dynsimp.synthesis.requirements import Goal, requirements

CONF = 300


def solve_design(*args, **kwargs):
    """``program.solve_design`` with every program modelled through cvxpy (its default builds
    them for Clarabel directly, :mod:`dynsimp.synthesis.conic`): the independent construction."""
    token = program.DIRECT.set(None)
    try:
        return program.solve_design(*args, **kwargs)
    finally:
        program.DIRECT.reset(token)


@pytest.fixture
def derive_calls(monkeypatch):
    """Count the calls of the symbolic derivation :func:`analyze` makes (it looks ``derive`` up
    in its module on every call)."""
    import importlib

    module = importlib.import_module("dynsimp.analysis.derive")
    calls = []
    real = module.derive

    def counted(robot, symbolic):
        calls.append(symbolic)
        return real(robot, symbolic)

    monkeypatch.setattr(module, "derive", counted)
    return calls


@pytest.mark.parametrize("as_json", [False, True])
def test_simplify_command_derives_once(derive_calls, as_json):
    args = ["simplify", "saha3", "--goal", "invariant", "--no-envelope"] + (["--json"] if as_json else [])
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert len(derive_calls) == 1, derive_calls
    if as_json:
        data = json.loads(result.output)
        assert data["conditions"] and data["element_conditions"] and data["conditions_scope"] == "goal"
        assert data["alternatives"] is None
    else:
        assert "conditions on the inertial parameters" in result.output
        assert "--conditions full" in result.output  # says what was left out, and how to get it


@pytest.mark.parametrize("name", ["planar2r", "saha3"])
def test_conditions_full_adds_the_alternatives(derive_calls, name):
    args = ["simplify", name, "--goal", "invariant", "--json", "--no-envelope"]
    result = CliRunner().invoke(app, [*args, "--conditions", "full"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    # the alternatives need the kinematics symbolic too: one derivation with every parameter
    # symbolic, and the goal's conditions from it (lengths and twists put back as numbers)
    assert len(derive_calls) == 1 and "a1" in derive_calls[0] and data["conditions_scope"] == "full"
    if name == "planar2r":
        texts = [[c["equation"] for c in option] for option in data["alternatives"]]
        assert ["Eq(a1, 0)"] in texts  # i_21 = a1 (m2 c2x + ...) cos q2: a1 = 0 removes the coupling
    # the same conditions as the default scope derives on its own, with the kinematics numbers
    derive_calls.clear()
    alone = json.loads(CliRunner().invoke(app, args).output)
    assert len(derive_calls) == 1 and "a1" not in derive_calls[0]
    assert data["conditions"] == alone["conditions"] and data["conditions"]
    assert data["element_conditions"] == alone["element_conditions"]


def test_conditions_bad_scope_is_one_error_line():
    result = CliRunner().invoke(app, ["simplify", "planar2r", "--goal", "invariant", "--conditions", "most"])
    assert result.exit_code == 2 and "dynsimp: error:" in result.output and "--conditions" in result.output


def test_terminal_and_json_show_the_same_conditions():
    result = simplify(models.saha3(), "invariant", configurations=CONF, envelopes=False)
    terminal = result.conditions
    assert result.to_dict()["conditions"] == terminal
    assert "alternatives" not in vars(result)  # not derived for the default JSON


@pytest.mark.parametrize(
    ("name", "goal", "freedom"),
    [
        ("puma560", "invariant", "redistribute"),
        ("puma560", "decoupled", "free"),
        ("saha3", "invariant", "redistribute"),
        ("saha3", "balanced", "free"),
        ("planar2r", "decoupled", "redistribute"),
    ],
)
def test_certificate_matches_the_modelled_program(name, goal, freedom):
    arm = getattr(models, name)()
    verdicts = []
    for r in requirements(arm, Goal.parse(goal)):
        if not len(r.rows):
            continue
        modelled = not solve_design(arm, [r], freedom, objective="feasibility").feasible
        assert confirm_infeasible(arm, r, freedom) == modelled, r.label
        verdicts.append(modelled)
    assert verdicts


def test_certificates_cover_both_verdicts():
    # the comparison above means something only if it sees feasible and infeasible requirements
    arm = models.puma560()
    seen = {confirm_infeasible(arm, r, "redistribute") for r in requirements(arm, Goal.parse("decoupled"))
            if len(r.rows)}
    assert seen == {True, False}


def test_structural_verdict_and_certificate_unchanged():
    result = simplify(models.puma560(), "invariant", configurations=CONF)
    assert result.structural and result.certified and not result.feasible
    assert result.certificate == (
        "recognized from the kinematics; each obstacle confirmed infeasible by the convex program on its own"
    )
    # every obstacle it blames is infeasible for the program modelled through cvxpy as well
    by_label = {r.label: r for r in result.requirements}
    for label in result.blamed:
        assert not solve_design(result.original, [by_label[label]], objective="feasibility").feasible


def _imports_cvxpy(*args: str) -> bool:
    code = (
        "import sys\nfrom dynsimp.cli import app\n"
        f"try:\n    app({list(args)!r})\nexcept SystemExit:\n    pass\n"
        "sys.stderr.write(str('cvxpy' in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    return done.stderr.strip().endswith("True")


def test_structural_verdict_does_not_import_sympy():
    code = (
        "import sys\nfrom dynsimp.cli import app\n"
        "try:\n    app(['simplify', 'puma560', '--goal', 'invariant', '--json'])\nexcept SystemExit:\n    pass\n"
        "sys.stderr.write(str('sympy' in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.stderr.strip().endswith("False"), done.stderr[-500:]


def test_help_and_uncertified_verdict_do_not_import_cvxpy():
    assert not _imports_cvxpy("simplify", "--help")
    # a structural verdict with --no-certify solves no program
    assert not _imports_cvxpy("simplify", "puma560", "--goal", "invariant", "--no-certify", "--json")
    # a design's programs are built for Clarabel directly (synthesis/conic.py) ...
    assert not _imports_cvxpy("simplify", "planar2r", "--goal", "invariant", "--json", "--no-envelope")
    # ... and one that module leaves to cvxpy (the inertia objective) imports it
    assert _imports_cvxpy("simplify", "planar2r", "--goal", "invariant", "--json", "--no-envelope",
                          "--objective", "inertia")


@pytest.mark.parametrize(
    ("name", "goal", "freedom", "locked", "partial"),
    [
        ("puma560", "decoupled", "redistribute", frozenset(), ()),
        ("puma560", "invariant", "free", frozenset({0}), ((2, "com"),)),
        ("saha3", "invariant", "redistribute", frozenset(), ((1, "inertia"),)),
        ("saha3", "balanced", "free", frozenset({2}), ((1, "mass"),)),
        # the kept mass centre of link 2 is what rules the goal out: the lock rows must count
        ("planar2r", "invariant", "redistribute", frozenset(), ((1, "com"),)),
        ("planar2r", "invariant", "free", frozenset({1}), ()),
    ],
)
def test_culprit_programs_match_the_modelled_program(name, goal, freedom, locked, partial):
    # explain.culprits asks these questions (one requirement, then growing prefixes), with the
    # links locked and the parts kept; cvxpy's model of the same program must answer alike
    from dynsimp.synthesis.certify import feasible

    arm = getattr(models, name)()
    active = [r for r in requirements(arm, Goal.parse(goal)) if len(r.rows)]
    questions = [[r] for r in active] + [active[:end] for end in range(2, len(active) + 1)]
    answers = []
    for reqs in questions:
        modelled = solve_design(arm, reqs, freedom, locked, partial=partial, objective="feasibility").feasible
        assert feasible(arm, reqs, freedom, locked, partial) == modelled, [r.label for r in reqs]
        answers.append(modelled)
    assert answers


def test_culprit_questions_see_both_answers():
    from dynsimp.synthesis.certify import feasible

    arm = models.puma560()
    active = [r for r in requirements(arm, Goal.parse("invariant")) if len(r.rows)]
    seen = {feasible(arm, [r], "free", frozenset({0}), ((2, "com"),)) for r in active}
    assert seen == {True, False}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_numbers_put_back_give_the_numeric_derivation(seed):
    # the numeric analysis a page shows comes from the conditions' symbolic one: it must be the
    # derivation done with numbers from the start, polynomial for polynomial
    import numpy as np

    from dynsimp.analysis import analyze, with_values
    from dynsimp.analysis.derive import derive
    from dynsimp.analysis.parameters import resolve_symbolic
    from random_robots import random_robot

    arm = random_robot(np.random.default_rng(seed), n=3)
    numeric = with_values(analyze(arm, symbolic="inertial"))
    reference = derive(arm, ())
    assert numeric.parameters == {} and numeric._derivation.gim == reference.gim
    assert numeric._derivation.gravity == reference.gravity
    assert [e.expression for e in numeric.elements] == [e.expression for e in analyze(arm).elements]
    # a symbolic angle: its cosine is no number of the numeric ring, so it is derived again
    kept = [n for n in resolve_symbolic(arm, "kinematic") if n.startswith(("alpha", "theta"))]
    if kept:
        assert with_values(analyze(arm, symbolic=kept[:1]))._derivation.gim == reference.gim


def test_report_with_a_goal_derives_no_numeric_analysis(derive_calls, tmp_path):
    from dynsimp.report.html import report

    report("saha3", None, "invariant", out=tmp_path / "r.html", samples=200, configurations=300, envelopes=False)
    # the alternatives' analysis (all symbolic); the conditions' (inertial symbolic) and the
    # formulas (every number) come from it, not from a second and third derivation
    assert len(derive_calls) == 1 and all(derive_calls), derive_calls


def test_help_does_not_import_pydantic():
    # typer validates option values with pydantic; the help needs no validator, and its import
    # was a third of `simplify --help` (the output itself is checked by the CLI tests)
    code = (
        "import sys\nfrom dynsimp.cli import app\n"
        "try:\n    app(['simplify', '--help'])\nexcept SystemExit:\n    pass\n"
        "sys.stderr.write(str('pydantic' in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.stderr.strip().endswith("False"), done.stderr[-500:]


def test_each_arm_is_verified_once_per_call(monkeypatch):
    # the fixes solve again for the same arm (here the joint blocks of a structural verdict):
    # measured again on the same states it would give the same figures, so it is measured once
    import collections

    from dynsimp.synthesis import verify as verification

    measured = collections.Counter()
    real = verification.gim

    def counted(robot, Q, *args, **kwargs):
        measured[(id(robot), len(Q))] += 1
        return real(robot, Q, *args, **kwargs)

    monkeypatch.setattr(verification, "gim", counted)
    result = simplify(models.planar2r(), "decoupled", configurations=CONF, envelopes=False)
    assert result.structural and result.fixes  # the blocks were tried
    assert measured and max(measured.values()) == 1, measured
    assert verification.MEMO.get() is None  # the memo lives for the call only
