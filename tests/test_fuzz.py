"""Property-based fuzzing of the readers (issue 11): mutated built-in and example files.

For every generated input, ``dynsimp info FILE --json`` either succeeds (exit 0) with a model
that is physically valid (it passes ``check_robot`` again and its GIM at rest is finite,
symmetric and positive semidefinite, checked here with NumPy's eigenvalues) or refuses it
(exit 2) with ONE line on stderr naming the file. Anything else (a traceback, exit 1, two
lines, a message without the file) is a failure.

The mutations work on the text and bytes of real files: numbers replaced by hostile ones,
lines dropped, duplicated or swapped, truncation, YAML features (anchors, aliases, tags, merge
keys, deep nesting, several documents), XML features (entities, DTDs, deep nesting) and
encodings (re-encoded, a byte flipped, a BOM added). They run in-process for speed; inputs
built to exhaust memory or time (alias bombs, entity expansion, huge files) run in a child
process with an address-space limit and a timeout (tests/limited.py).

``make test`` runs a bounded number of examples; ``make fuzz`` (``DYNSIMP_FUZZ=long``) many more.
"""

from __future__ import annotations

import json
import os
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.io.modelfile import to_model_text
from dynsimp.io.urdf import to_urdf
from dynsimp.loops import ClosedLoopRobot
from dynsimp.model import check_robot
from limited import run_limited

settings.register_profile(
    "default", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.register_profile("long", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("long" if os.environ.get("DYNSIMP_FUZZ") == "long" else "default")

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
YAML_SEEDS = [p.read_text() for p in sorted(EXAMPLES.glob("*.yaml"))]
YAML_SEEDS += [to_model_text(models.get(n)) for n in models.names()]
URDF_SEEDS = [to_urdf(models.get(n)) for n in models.names()]

HOSTILE_NUMBERS = [
    "1e308", "-1e308", "1e400", "1" + "0" * 400, "nan", "inf", "-inf", ".inf", ".nan", "1_0", "0x1F",
    "0o17", "1:30", "-1", "-0.0", "0", "1e-320", "5e-324", "1.5.3", "", " ", "١", "1e", "+", "--1",
    "1e1000000", "9" * 60, "0.1e-400", "true", "null", "~", "[1, 2]", "{a: 1}", "'1.0'", "1e3", "1001",
]  # fmt: skip
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")
YAML_FEATURES = [
    "&a ", "*a", "!!python/object:os.system ", "!!binary aGVsbG8= ", "!!set ", "<<: {mass: 1}\n", "---\n",
    "? [1, 2]\n: x\n", "{", "[" * 200 + "]" * 200, "\t", "%YAML 1.1\n", "!!float ", "!!int ", "@", "`",
    "name: dup\n", "1: x\n", "\x00", "\ufeff", "'", '"\\x"', "&a [1]\n*a: 2\n",
]  # fmt: skip
XML_FEATURES = [
    '<!DOCTYPE robot [<!ENTITY e "1">]>', "&e;", "&undefined;", "<!-- -- -->", "<![CDATA[x]]>", "<?pi x?>",
    '<!DOCTYPE r SYSTEM "file:///etc/passwd">', "<link/>", '<link name="base"/>', "<joint/>", "<" * 3,
    "<a>" * 300 + "</a>" * 300, "\x00", '<robot name="x">', "</robot>", 'xmlns:x="urn:x"', "<xacro:property/>",
]  # fmt: skip
ENCODINGS = ["utf-8", "utf-8-sig", "utf-16", "utf-32", "latin-1", "utf-16-le", "cp1252"]

runner = CliRunner()


@st.composite
def mutated(draw, seeds: list[str], features: list[str]) -> bytes:
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["number", "number", "float", "lines", "feature", "truncate", "chars"]))
        if kind in ("number", "float"):
            spans = [m.span() for m in NUMBER.finditer(text)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                value = draw(st.sampled_from(HOSTILE_NUMBERS)) if kind == "number" else repr(draw(st.floats()))
                text = text[:a] + value + text[b:]
        elif kind == "lines" and text:
            lines = text.splitlines(keepends=True)
            i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
            op = draw(st.sampled_from(["drop", "duplicate", "swap"]))
            if op == "drop":
                del lines[i]
            elif op == "duplicate":
                lines.insert(j, lines[i])
            else:
                lines[i], lines[j] = lines[j], lines[i]
            text = "".join(lines)
        elif kind == "feature":
            at = draw(st.integers(0, len(text)))
            text = text[:at] + draw(st.sampled_from(features)) + text[at:]
        elif kind == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        elif kind == "chars":
            at = draw(st.integers(0, len(text)))
            text = text[:at] + draw(st.text(max_size=8)) + text[at:]
    encoding = draw(st.sampled_from(ENCODINGS))
    data = text.encode(encoding, errors="replace")
    if draw(st.booleans()) and data:  # flip one byte
        at = draw(st.integers(0, len(data) - 1))
        data = data[:at] + bytes([data[at] ^ draw(st.integers(1, 255))]) + data[at + 1 :]
    return data


def assert_exit_0_valid_or_2_one_line(path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = runner.invoke(app, ["info", str(path), "--json"])
    try:
        stderr = result.stderr
    except ValueError:
        stderr = ""
    lines = [line for line in stderr.splitlines() if not line.startswith("dynsimp: warning:")]
    if result.exit_code == 0:
        json.loads(result.stdout)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = dynsimp.load(path)
        if isinstance(robot, ClosedLoopRobot):  # `info` prints closed-loop arms too: at their reference
            robot.tree.check()
            M = dynsimp.gim(robot, robot.reference_actuated)
        else:
            check_robot(robot)
            M = dynsimp.gim(robot, np.zeros(robot.dof))
        assert np.isfinite(M).all() and np.allclose(M, M.T, rtol=1e-12, atol=1e-12 * max(1.0, abs(M).max()))
        assert np.linalg.eigvalsh(M).min() >= -1e-9 * max(1.0, abs(M).max())
        return
    assert result.exit_code == 2, (result.exit_code, result.exception, result.output)
    assert len(lines) == 1, stderr
    assert str(path) in lines[0], lines[0]
    assert "Traceback" not in result.output


@given(data=mutated(YAML_SEEDS, YAML_FEATURES))
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_mutated_model_files(tmp_path, data):
    path = tmp_path / "fuzz.yaml"
    path.write_bytes(data)
    assert_exit_0_valid_or_2_one_line(path)


@given(data=mutated(URDF_SEEDS, XML_FEATURES))
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_mutated_urdf_files(tmp_path, data):
    path = tmp_path / "fuzz.urdf"
    path.write_bytes(data)
    assert_exit_0_valid_or_2_one_line(path)


def _alias_bomb() -> str:
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    lines += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 9)}]" for k in range(1, 9)]
    return "\n".join(lines) + "\nname: *a8\nconvention: standard\njoints: []\n"


def _entity_bomb() -> str:
    entities = ['<!ENTITY l0 "lol">'] + [f'<!ENTITY l{k} "{f"&l{k - 1};" * 10}">' for k in range(1, 10)]
    return f'<?xml version="1.0"?><!DOCTYPE robot [{"".join(entities)}]><robot name="&l9;"><link name="a"/></robot>'


HOSTILE_FILES = {  # built when the test runs: some are tens of megabytes
    "alias.yaml": _alias_bomb,
    "entities.urdf": _entity_bomb,
    "deep.yaml": lambda: "name: " + "[" * 100_000 + "]" * 100_000 + "\n",
    "deep.urdf": lambda: "<robot>" + "<a>" * 100_000 + "</a>" * 100_000 + "</robot>",
    "huge.yaml": lambda: "name: x\n" + "# padding\n" * 4_000_000,
    "longnumber.urdf": lambda: to_urdf(models.planar2r()).replace('value="2.0"', 'value="' + "1" * 10**6 + '"', 1),
}


@pytest.mark.parametrize("name", sorted(HOSTILE_FILES))
def test_hostile_files_in_a_bounded_child(tmp_path, name):
    path = tmp_path / name
    path.write_text(HOSTILE_FILES[name]())
    run = run_limited("info", str(path), timeout=120)
    assert run.returncode == 2, (run.returncode, run.stderr[-2000:])
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0], run.stderr[-2000:]
