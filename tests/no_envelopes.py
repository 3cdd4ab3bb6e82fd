"""The synthesis without envelopes, for the tests about everything else (partial goals, the
price, objectives, codegen and control of a design, reports): envelopes are on by default and
tests/test_envelopes.py is about them."""

from __future__ import annotations

import dynsimp


def simplify(*args, **kwargs):
    kwargs.setdefault("envelopes", False)
    return dynsimp.simplify(*args, **kwargs)
