"""Every fix a verdict lists as proved, applied as a user would (its option typed), gives a
verified design: the fix's proof is the full solve with that option, not a relaxed program.

The Panda case is issue 15's: ``balanced --freedom free`` used to list ``--keep 0`` because the
feasibility program has a design without the limit, while the full solve with ``--keep 0`` drives
three links to a fraction of a gram and its design leaves link 7's envelope."""

from __future__ import annotations

import pytest

import dynsimp
from dynsimp import models
from fix_options import fix_arguments
from robot_data import erd_path

CONF = 1000


def check_every_proved_fix(robot, goal: str, freedom: str, fixes) -> list[dict]:
    result = dynsimp.simplify(robot, goal, freedom=freedom, configurations=CONF, fixes=fixes)
    assert not result.feasible
    proved = [fix for fix in result.fixes if fix["feasible"]]
    for fix in proved:
        options = {"freedom": freedom, **fix_arguments(fix["option"])}
        again = dynsimp.simplify(robot, goal, **options, configurations=CONF, fixes=False)
        assert again.feasible, (fix["option"], again.reason)
        assert again.verification.meets(again.goal)
    return result.fixes


@pytest.mark.parametrize(("goal", "freedom"), [("balanced", "free"), ("balanced", "redistribute")])
def test_planar_arm_every_listed_fix_applied_is_verified(goal, freedom):
    fixes = check_every_proved_fix(models.planar2r(), goal, freedom, "inner")
    kinds = {fix["kind"] for fix in fixes if fix["feasible"]}
    # both paths are exercised: a lifted limit (free) and another freedom (masses kept)
    assert kinds >= ({"limit"} if freedom == "free" else {"freedom"})


def test_panda_keep_zero_is_listed_only_when_its_full_solve_is_verified():
    robot = dynsimp.load(erd_path("panda_description/urdf/panda.urdf"), tip="panda_link7")
    fixes = check_every_proved_fix(robot, "balanced", "free", "room")
    keep = [fix for fix in fixes if fix["option"] == "--keep 0"]
    # the feasibility program has a design without the limit (it still binds, and is tried) ...
    assert keep
    # ... and whether it is listed as proved is the full solve's verdict, which the loop above checked
    for fix in keep:
        assert fix["feasible"] or "envelope" in fix["reason"]


@pytest.mark.parametrize(("goal", "freedom"), [("invariant", "redistribute"), ("balanced", "redistribute")])
def test_first_fix_search_is_the_inner_search_up_to_its_first_proved_fix(goal, freedom):
    # a joint block's confirmation seeks its fixes only up to the first proved one (the one
    # block_fixes takes): the rows must be the full search's, in its order, up to that one
    arm = models.planar2r()
    whole = dynsimp.simplify(arm, goal, freedom=freedom, configurations=CONF, fixes="inner").fixes
    first = dynsimp.simplify(arm, goal, freedom=freedom, configurations=CONF, fixes="first").fixes
    end = next(i for i, fix in enumerate(whole) if fix["feasible"]) + 1
    assert first == whole[:len(first)]  # the same rows, in the same order
    assert len(first) >= end  # up to the first proved fix at least ...
    assert len(first) < len(whole)  # ... and not the whole search (these arms find more after it)
