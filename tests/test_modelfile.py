"""The dynsimp model file (YAML): exact round trips, angles in degrees, and every bad input.

Every bad-input test checks that the :class:`ModelError` names the file, the joint or link, and
the field, both as attributes (``err.file``, ``err.joint``, ``err.link``, ``err.field``) and in
the message a user reads.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

import dynsimp
from dynsimp import models
from dynsimp.io.modelfile import load_model, parse_model, to_model_text
from dynsimp.model import DHRow, Joint, Limits, ModelError, Origin
from random_robots import random_robot

FILE = "arm.yaml"

STANDARD = {
    "name": "arm",
    "convention": "standard",
    "joints": [
        {
            "name": "shoulder",
            "type": "revolute",
            "dh": {"a": 0.5, "alpha": "90deg", "b": 0.1, "theta": 0},
            "limits": {"lower": "-170deg", "upper": "170deg", "velocity": 2.0, "effort": 40.0},
            "armature": 0.01,
            "link": {
                "name": "upper",
                "mass": 2.0,
                "com": [-0.25, 0, 0],
                "inertia": {"ixx": 0.001, "iyy": 0.04, "izz": 0.04, "ixy": 0, "ixz": 0, "iyz": 0},
            },
        },
        {
            "name": "elbow",
            "type": "prismatic",
            "dh": {"a": 0.4, "alpha": 0, "b": 0, "theta": "-90deg"},
            "limits": {"lower": 0.0, "upper": 0.3},
            "link": {"name": "fore", "mass": 1.0, "com": [0, 0, -0.1], "inertia": [0.01, 0.01, 0.001, 0, 0, 0]},
        },
    ],
}

URDF = {
    "name": "arm",
    "convention": "urdf",
    "joints": [
        {
            "name": "shoulder",
            "type": "revolute",
            "origin": {"xyz": [0, 0, 0.3], "rpy": ["90deg", 0, 0]},
            "axis": [0, 1, 0],
            "link": {"name": "upper", "mass": 2.0, "com": [0.25, 0, 0], "inertia": [0.001, 0.04, 0.04, 0, 0, 0]},
        },
        {
            "name": "wrist",
            "type": "continuous",
            "origin": {"xyz": [0.5, 0, 0]},
            "axis": [1, 0, 0],
            "link": {"name": "hand", "mass": 0.5, "inertia": [0.001, 0.001, 0.001, 0, 0, 0]},
        },
    ],
}


def text_of(data: dict) -> str:
    return yaml.safe_dump(data, sort_keys=False)


def edited(base: dict, edit) -> str:
    data = copy.deepcopy(base)
    edit(data)
    return text_of(data)


def expect_error(
    text: str, *, field: str | None, joint: str | None = None, link: str | None = None, words: tuple[str, ...] = ()
) -> ModelError:
    with pytest.raises(ModelError) as info:
        parse_model(text, file=FILE)
    err = info.value
    assert err.file == FILE
    assert err.field == field, str(err)
    assert err.joint == joint, str(err)
    assert err.link == link, str(err)
    message = str(err)
    assert message.startswith(f"{FILE}: ")
    if joint:
        assert f"joint {joint}" in message
    if link:
        assert f"link {link}" in message
    if field:
        assert field in message
    for word in words:
        assert word in message, message
    return err


# ---------------------------------------------------------------------------------------------
# the good files


def test_the_two_examples_parse():
    arm = parse_model(text_of(STANDARD), file=FILE)
    assert arm.convention == "standard" and arm.joint_types == ("revolute", "prismatic")
    deg = math.pi / 180  # how the reader turns "90deg" into radians
    assert arm.joints[0].dh == DHRow(0.5, 90 * deg, 0.1, 0.0)
    assert arm.joints[0].dh.alpha == pytest.approx(math.pi / 2, rel=1e-15)
    assert arm.joints[1].dh.theta == -90 * deg
    assert arm.joints[0].limits == Limits(-170 * deg, 170 * deg, 2.0, 40.0)
    assert arm.links[1].inertial.inertia == (0.01, 0.01, 0.001, 0.0, 0.0, 0.0)  # list form of inertia
    assert arm.gravity == (0.0, 0.0, -9.81)  # the default
    arm = parse_model(text_of(URDF), file=FILE)
    assert arm.joints[0].origin == Origin((0.0, 0.0, 0.3), (90 * deg, 0.0, 0.0))
    assert arm.joints[1].type == "revolute"  # continuous is revolute
    assert arm.joints[1].axis == (1.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("written", "radians"),
    [
        ("90deg", math.pi / 2),
        ("-45deg", -math.pi / 4),
        ("180 deg", math.pi),
        ("1.5rad", 1.5),
        ("0.25", 0.25),
        (1, 1.0),
        ("1e1deg", math.pi / 18),
    ],
)
def test_angles(written, radians):
    data = copy.deepcopy(STANDARD)
    data["joints"][0]["dh"]["alpha"] = written
    assert parse_model(text_of(data)).joints[0].dh.alpha == pytest.approx(radians, rel=1e-15)


def test_degrees_only_on_angles():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][0]["dh"].update(a="90deg")),
        field="dh.a",
        joint="shoulder",
        words=("expected a number",),
    )
    # a prismatic joint's limits are lengths
    expect_error(
        edited(STANDARD, lambda d: d["joints"][1]["limits"].update(upper="10deg")), field="limits.upper", joint="elbow"
    )


def test_d_is_an_alias_of_b():
    data = copy.deepcopy(STANDARD)
    row = data["joints"][0]["dh"]
    row["d"] = row.pop("b")
    assert parse_model(text_of(data)) == parse_model(text_of(STANDARD))
    row["b"] = 0.1
    expect_error(text_of(data), field="dh.b", joint="shoulder")


# ---------------------------------------------------------------------------------------------
# round trips


@pytest.mark.parametrize("name", models.names())
def test_round_trip_built_in(name):
    robot = models.get(name)
    text = to_model_text(robot)
    assert parse_model(text) == robot
    assert to_model_text(parse_model(text)) == text  # and the writer is stable


def test_round_trip_random_robots():
    rng = np.random.default_rng(20240)
    for k in range(300):
        robot = random_robot(rng, convention=("urdf", "standard", "modified")[k % 3])
        assert parse_model(to_model_text(robot)) == robot, robot


def test_round_trip_keeps_angles_in_degrees():
    """An angle read as '123.456789deg' is written back the same (it used to become '123.457deg')."""
    data = copy.deepcopy(STANDARD)
    data["joints"][0]["dh"]["alpha"] = "123.456789deg"
    robot = parse_model(text_of(data))
    text = to_model_text(robot)
    assert "alpha: 123.456789deg" in text
    assert parse_model(text) == robot
    assert "alpha: 90deg" in to_model_text(parse_model(text_of(STANDARD)))


def test_round_trip_of_unusual_numbers():
    """Exact floats survive: tiny, huge, negative zero, and angles that are not whole degrees."""
    robot = models.planar2r()
    joint = robot.joints[0]
    odd = Joint(
        joint.name,
        joint.type,
        dh=DHRow(a=1e-300, alpha=0.1, b=-0.0, theta=math.pi / 7),
        limits=Limits(-math.pi, 1e-9, 1e300, None),
        armature=2.5e-7,
    )
    robot = robot.replace(joints=(odd, *robot.joints[1:]))
    assert parse_model(to_model_text(robot)) == robot


def test_save_and_load(tmp_path):
    robot = models.puma560()
    path = tmp_path / "puma.yaml"
    dynsimp.save(robot, path)
    assert dynsimp.load(path) == robot
    assert load_model(path) == robot
    assert path.read_text().startswith("# dynsimp model file")


def test_save_refuses_to_overwrite(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text("my own notes\n")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        dynsimp.save(models.saha3(), path)
    assert path.read_text() == "my own notes\n"  # untouched
    dynsimp.save(models.saha3(), path, overwrite=True)
    assert dynsimp.load(path) == models.saha3()


def test_load_errors_name_the_path(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text(edited(STANDARD, lambda d: d["joints"][1]["link"].update(mass=-1.0)))
    with pytest.raises(ModelError) as info:
        dynsimp.load(path)
    err = info.value
    assert (err.file, err.link, err.field) == (str(path), "fore", "mass")
    assert str(err).startswith(f"{path}: link fore: mass: ")
    missing = tmp_path / "missing.yaml"
    for loader in (dynsimp.load, load_model):
        with pytest.raises(ModelError, match=r"(?i)no such file|cannot read") as info:
            loader(missing)
        assert info.value.file == str(missing)


# ---------------------------------------------------------------------------------------------
# bad input: the file as a whole


def test_not_yaml():
    err = expect_error("name: arm\njoints: [unclosed\n", field=None, words=("not valid YAML", "line"))
    assert err.joint is None and err.link is None


@pytest.mark.parametrize("text", ["- a\n- b\n", "just a string\n", "", "42\n"])
def test_not_a_mapping(text):
    expect_error(text, field=None, words=("mapping",))


def test_missing_convention_is_not_guessed():
    data = copy.deepcopy(STANDARD)
    del data["convention"]
    expect_error(text_of(data), field="convention", words=("standard", "modified", "urdf", "None"))


@pytest.mark.parametrize("convention", ["dh", "Standard", "craig", 1])
def test_unknown_convention(convention):
    expect_error(
        edited(STANDARD, lambda d: d.update(convention=convention)), field="convention", words=(repr(convention),)
    )


def test_unknown_top_level_key():
    expect_error(edited(STANDARD, lambda d: d.update(gravitee=[0, 0, -9.81])), field="model", words=("gravitee",))


@pytest.mark.parametrize("joints", [[], None, {"name": "j"}])
def test_joints_must_be_a_list(joints):
    expect_error(edited(STANDARD, lambda d: d.update(joints=joints)), field="joints")


def test_joint_must_be_a_mapping():
    expect_error(edited(STANDARD, lambda d: d["joints"].append("elbow2")), field="joints[3]")


# ---------------------------------------------------------------------------------------------
# bad input: joints


def test_unknown_joint_key():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][1].update(axes=[0, 0, 1])), field="joint", joint="elbow", words=("axes",)
    )


def test_unknown_dh_key():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][0]["dh"].update(r=0.1)), field="dh", joint="shoulder", words=("'r'",)
    )


def test_unknown_limits_key():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][0]["limits"].update(torque=3)),
        field="limits",
        joint="shoulder",
        words=("torque",),
    )


@pytest.mark.parametrize("jtype", ["spherical", "floating", "fixed", "planar", "Revolute", None])
def test_bad_joint_type(jtype):
    def edit(d):
        if jtype is None:
            del d["joints"][1]["type"]
        else:
            d["joints"][1]["type"] = jtype

    expect_error(edited(STANDARD, edit), field="type", joint="elbow", words=(repr(jtype),))


def test_dh_row_with_convention_urdf():
    expect_error(
        edited(URDF, lambda d: d["joints"][0].update(dh={"a": 0.1})),
        field="dh",
        joint="shoulder",
        words=("standard or modified",),
    )


def test_origin_with_convention_standard():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][0].update(origin={"xyz": [0, 0, 1]})),
        field="origin",
        joint="shoulder",
        words=("urdf",),
    )


def test_axis_with_convention_modified():
    text = edited(STANDARD, lambda d: (d.update(convention="modified"), d["joints"][1].update(axis=[0, 0, 1])))
    expect_error(text, field="axis", joint="elbow", words=("urdf", "modified"))


def test_dh_convention_needs_a_dh_row():
    expect_error(edited(STANDARD, lambda d: d["joints"][1].pop("dh")), field="dh", joint="elbow")


@pytest.mark.parametrize("axis", [[0, 0, 0], [0, 0, 2], [1, 1, 0], [0, 0.999, 0]])
def test_axis_must_be_a_unit_vector(axis):
    expect_error(
        edited(URDF, lambda d: d["joints"][1].update(axis=axis)), field="axis", joint="wrist", words=("unit vector",)
    )


def test_negative_armature():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][0].update(armature=-0.1)),
        field="armature",
        joint="shoulder",
        words=("negative",),
    )


def test_duplicate_joint_names():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][1].update(name="shoulder")),
        field="name",
        joint="shoulder",
        words=("duplicate joint",),
    )


def test_duplicate_link_names():
    expect_error(
        edited(STANDARD, lambda d: d["joints"][1]["link"].update(name="upper")),
        field="name",
        link="upper",
        words=("duplicate link",),
    )


# ---------------------------------------------------------------------------------------------
# bad input: numbers and vectors


@pytest.mark.parametrize(
    ("path", "value", "field", "where"),
    [
        (("joints", 0, "dh", "a"), "long", "dh.a", ("joint", "shoulder")),
        (("joints", 0, "dh", "alpha"), "right angle", "dh.alpha", ("joint", "shoulder")),
        (("joints", 0, "dh", "b"), [0.1], "dh.b", ("joint", "shoulder")),
        (("joints", 0, "limits", "upper"), "lots", "limits.upper", ("joint", "shoulder")),
        (("joints", 0, "limits", "effort"), {"max": 3}, "limits.effort", ("joint", "shoulder")),
        (("joints", 0, "armature", None), "some", "armature", ("joint", "shoulder")),
        (("joints", 1, "link", "mass"), "heavy", "mass", ("link", "fore")),
        (("joints", 1, "link", "mass"), True, "mass", ("link", "fore")),
        (("joints", 1, "link", "mass"), float("inf"), "mass", ("link", "fore")),
        (("joints", 1, "link", "mass"), float("nan"), "mass", ("link", "fore")),
        (("joints", 1, "link", "com"), [0, "x", 0], "com[1]", ("link", "fore")),
        (("joints", 0, "link", "inertia"), {"ixx": "big"}, "inertia.ixx", ("link", "upper")),
        (("gravity", None, None, None), [0, 0, "down"], "gravity[2]", None),
    ],
)
def test_non_numeric_values(path, value, field, where):
    def edit(d):
        target = d
        keys = [k for k in path if k is not None]
        for key in keys[:-1]:
            target = target[key]
        target[keys[-1]] = value

    kw = {where[0]: where[1]} if where else {}
    expect_error(edited(STANDARD, edit), field=field, **kw)


@pytest.mark.parametrize(
    ("base", "edit", "field", "where"),
    [
        (STANDARD, lambda d: d["joints"][1]["link"].update(com=[0, 0]), "com", ("link", "fore")),
        (STANDARD, lambda d: d["joints"][1]["link"].update(com=[0, 0, 0, 1]), "com", ("link", "fore")),
        (STANDARD, lambda d: d["joints"][1]["link"].update(com=0.1), "com", ("link", "fore")),
        (STANDARD, lambda d: d["joints"][1]["link"].update(inertia=[1, 1, 1, 0, 0]), "inertia", ("link", "fore")),
        (STANDARD, lambda d: d.update(gravity=[0, -9.81]), "gravity", None),
        (URDF, lambda d: d["joints"][0].update(axis=[0, 1]), "axis", ("joint", "shoulder")),
        (URDF, lambda d: d["joints"][0]["origin"].update(xyz=[0, 0]), "origin.xyz", ("joint", "shoulder")),
        (URDF, lambda d: d["joints"][0]["origin"].update(rpy=[0, 0, 0, 0]), "origin.rpy", ("joint", "shoulder")),
        (URDF, lambda d: d.update(base={"xyz": [1, 2]}), "base.xyz", None),
    ],
)
def test_wrong_vector_length(base, edit, field, where):
    kw = {where[0]: where[1]} if where else {}
    expect_error(edited(base, edit), field=field, words=("3 numbers",) if field != "inertia" else ("6 numbers",), **kw)


# ---------------------------------------------------------------------------------------------
# bad input: physics


def _link(d, **changes):
    d["joints"][1]["link"].update(changes)


def test_unknown_link_key():
    expect_error(edited(STANDARD, lambda d: _link(d, masss=1.0)), field="link", link="fore", words=("masss",))


def test_unknown_inertia_key():
    expect_error(
        edited(STANDARD, lambda d: _link(d, inertia={"ixx": 1, "izx": 0})), field="inertia", link="fore", words=("izx",)
    )


def test_negative_mass():
    expect_error(edited(STANDARD, lambda d: _link(d, mass=-1.0)), field="mass", link="fore", words=("negative",))


def test_inertia_not_positive_semidefinite():
    # principal moments of [[1, 2, 0], [2, 1, 0], [0, 0, 1]] are -1, 1, 3
    expect_error(
        edited(STANDARD, lambda d: _link(d, inertia=[1, 1, 1, 2, 0, 0])),
        field="inertia",
        link="fore",
        words=("positive semidefinite",),
    )
    expect_error(
        edited(STANDARD, lambda d: _link(d, inertia=[-0.1, 1, 1, 0, 0, 0])),
        field="inertia",
        link="fore",
        words=("positive semidefinite",),
    )


def test_triangle_inequality():
    # PUMA 560 link 3 as published: 0.086 > 0.066 + 0.0125
    expect_error(
        edited(STANDARD, lambda d: _link(d, inertia=[0.066, 0.086, 0.0125, 0, 0, 0])),
        field="inertia",
        link="fore",
        words=("triangle inequality",),
    )
    # met with equality (a flat body) is physical
    parse_model(edited(STANDARD, lambda d: _link(d, inertia=[0.066, 0.086, 0.020, 0, 0, 0])))


def test_inertia_without_mass():
    # PUMA 560 link 1 as published: m = 0, Iyy = 0.35
    expect_error(
        edited(STANDARD, lambda d: _link(d, mass=0, inertia=[0, 0.35, 0, 0, 0, 0])),
        field="inertia",
        link="fore",
        words=("inertia without mass",),
    )


def test_massless_link_is_legal():
    def edit(d):
        _link(d, mass=0, inertia=[0] * 6)  # a massless middle link, as tool0 or ee_link in URDFs
        tool = {"name": "tool", "mass": 0.1, "inertia": [1e-4, 1e-4, 1e-4, 0, 0, 0]}
        d["joints"].append({"name": "tip", "type": "revolute", "dh": {}, "link": tool})

    robot = parse_model(edited(STANDARD, edit))
    assert robot.links[1].inertial.is_massless and robot.dof == 3
