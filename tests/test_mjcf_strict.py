"""MJCF files read through io/strict.py: bounded reads, declared encodings, one-line errors.

Reference: the same document read from a UTF-8 string (MuJoCo compiles both; the arms must be
equal), and the error contract (file, field) of dynsimp.io.strict.
"""

from __future__ import annotations

import pytest

import dynsimp
from dynsimp.io.mjcf import FIVEBAR_EXAMPLE, parse_mjcf
from dynsimp.model import ModelError

pytest.importorskip("mujoco")

NAMED = FIVEBAR_EXAMPLE.replace('<mujoco model="fivebar_mjcf">', '<mujoco model="fivebar_mjcf"><!-- Fünfgelenk -->')


@pytest.mark.parametrize(
    "encoding, data",
    [
        ("utf-16", NAMED.strip().encode("utf-16")),  # byte-order mark
        ("latin-1", ('<?xml version="1.0" encoding="ISO-8859-1"?>' + NAMED.strip()).encode("latin-1")),
    ],
)
def test_declared_encodings_load(tmp_path, encoding, data):
    path = tmp_path / f"arm-{encoding}.xml"
    path.write_bytes(data)
    assert dynsimp.load(path) == parse_mjcf(NAMED)


def test_unreadable_files_are_one_line_errors(tmp_path):
    bad = tmp_path / "bad.mjcf"
    bad.write_bytes(b'<?xml version="1.0" encoding="utf-8"?>' + NAMED.strip().encode("latin-1"))  # not UTF-8
    with pytest.raises(ModelError) as info:
        dynsimp.load(bad)
    assert info.value.file == str(bad) and info.value.field == "encoding" and "\n" not in str(info.value)
    folder = tmp_path / "folder.mjcf"
    folder.mkdir()
    with pytest.raises(ModelError, match="cannot read: it is a directory") as info:
        dynsimp.io.mjcf.load_mjcf(folder)
    assert info.value.file == str(folder)


def test_joint_anchor_round_trip_and_compile_errors_on_one_line(tmp_path):
    from dynsimp.synthesis.closed_loop import simplify_closed_loop

    text = FIVEBAR_EXAMPLE.replace('<joint name="elbow" type="hinge" axis="0 0 1"/>',
                                   '<joint name="elbow" type="hinge" axis="0 0 1" pos="0 0 0"/>')
    source = tmp_path / "arm.xml"
    source.write_text(text)
    arm = dynsimp.load(source)
    design = simplify_closed_loop(arm, "decoupled", configurations=300).modified
    dynsimp.save(design, tmp_path / "design.xml")  # the anchor "0 0 0" reads
    assert dynsimp.load(tmp_path / "design.xml").tree.links != arm.tree.links
    # what MuJoCo refuses is a one-line error naming the file
    with pytest.raises(ModelError) as info:
        parse_mjcf(text.replace('pos="0 0 0"', 'pos="0 0 1_0"'), file="hostile.xml")
    assert str(info.value).startswith("hostile.xml: MuJoCo cannot compile it") and "\n" not in str(info.value)


def test_latin1_design_keeps_its_declaration_and_is_decoupled_in_mujoco(tmp_path):
    import mujoco
    import numpy as np
    from scipy.linalg import null_space

    from dynsimp.synthesis.closed_loop import simplify_closed_loop

    source = tmp_path / "latin.xml"
    source.write_bytes(('<?xml version="1.0" encoding="ISO-8859-1"?>\n' + NAMED.strip()).encode("latin-1"))
    arm = dynsimp.load(source)
    design = simplify_closed_loop(arm, "decoupled", configurations=300).modified
    out = tmp_path / "design.xml"
    dynsimp.save(design, out)
    written = out.read_bytes().decode("utf-8")  # written as UTF-8, and the declaration says so
    assert written.startswith('<?xml version="1.0"?>\n<mujoco model="fivebar_mjcf"><!-- Fünfgelenk -->')
    model = mujoco.MjModel.from_xml_path(str(out))
    data = mujoco.MjData(model)
    again = dynsimp.load(out)
    for qa in again.reference_actuated + np.array([[0.2, -0.1], [-0.3, 0.3]]):
        data.qpos[:] = again.assemble(qa)
        mujoco.mj_forward(model, data)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M)
        rows = np.asarray(data.efc_type) == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        N = null_space(np.asarray(data.efc_J).reshape(-1, model.nv)[rows], rcond=1e-9)
        G = N @ np.linalg.inv(N[list(again.active_index)])
        Mr = G.T @ M @ G
        assert abs(Mr[1, 0]) < 1e-9 * abs(Mr).max()
