"""The :func:`dynsimp.simplify` keywords a listed fix's option text stands for, read as the command
line reads those flags: shared by tests/test_fixes_applied.py and docs/scripts/limits_check.py,
which apply every fix a verdict lists as a user would type it."""

from __future__ import annotations

import shlex

from dynsimp.io.geometry import parse_envelope_option


def fix_arguments(option: str) -> dict:
    """The ``simplify`` keywords of a fix's ``--option`` text (``ValueError`` for a flag not known here)."""
    words, out = shlex.split(option), {}
    for flag, value in zip(words[::2], words[1::2], strict=True):
        if flag == "--envelope":
            key, envelope = parse_envelope_option(value)
            out.setdefault("envelope_overrides", {})[int(key) if key.isdigit() else key] = envelope
        elif flag in ("--freedom", "--joints", "--kinematics"):
            out[flag[2:]] = value
        elif flag == "--keep":
            out["keep"] = float(value)
        elif flag in ("--density", "--max-added-mass"):
            out[flag[2:].replace("-", "_")] = None if value == "none" else float(value)
        else:
            raise ValueError(f"a fix option not known here: {option}")
    return out
