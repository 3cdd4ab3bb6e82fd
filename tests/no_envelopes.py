"""The synthesis without envelopes and without the limits, for the tests about everything else
(partial goals, the price, objectives, codegen and control of a design, reports): envelopes and
the limits (structure kept, density, added mass) are on by default, and tests/test_envelopes.py
and tests/test_limits.py are about them. ``without_limits`` keeps the envelopes."""

from __future__ import annotations

import dynsimp

#: The limits lifted: free redistribution (keep 0), no density cap, no added-mass bound, no
#: fixes tried for an infeasible goal.
LIFTED = {"keep": 0.0, "density": None, "max_added_mass": None, "fixes": False}


def without_limits(*args, **kwargs):
    for key, value in LIFTED.items():
        kwargs.setdefault(key, value)
    return dynsimp.simplify(*args, **kwargs)


def simplify(*args, **kwargs):
    kwargs.setdefault("envelopes", False)
    return without_limits(*args, **kwargs)
