"""``dynsimp simulate``: the JSON contract, the figures, --compare with a design written by
``simplify``, and bad input (exit 2, one line naming the file, line and field)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from no_envelopes import simplify
from pin_reference import PinReference

runner = CliRunner()
ARM_KEYS = {"name", "rms_error", "peak_error", "peak_torque", "tracking_saturated", "controller_ops",
            "controller_time_us", "pole_spread", "settling_time", "overshoot", "final_error", "saturated"}
STAT_KEYS = {"median", "min", "max", "spread"}


def invoke(*args: str):
    return runner.invoke(app, list(args))


def error_text(result) -> str:
    try:
        return result.stderr
    except ValueError:  # older Click mixes stderr into output
        return result.output


@pytest.fixture(scope="module")
def design(tmp_path_factory):
    """saha3 made invariant and balanced by simplify, written as a URDF."""
    path = tmp_path_factory.mktemp("design") / "saha3-invariant-balanced.urdf"
    result = simplify(dynsimp.models.saha3(), "invariant,balanced")
    assert result.feasible
    result.save(path)
    return path


def test_json_has_exactly_the_documented_fields_and_compares_the_design(design, tmp_path):
    out = tmp_path / "plots"
    result = invoke("simulate", "saha3", "--duration", "0.4", "--compare", str(design), "--out", str(out), "--json",
                    "--starts", "3")
    assert result.exit_code == 0, error_text(result)
    data = json.loads(result.stdout)
    assert set(data) == {"controller", "trajectory", "duration", "conditions", "starts", "arms", "separation"}
    assert (data["controller"], data["trajectory"], data["duration"]) == ("pd", "min-jerk", 0.4)
    assert data["conditions"] == {"rate": 1000.0, "saturation": True, "noise": 0.0, "encoder_bits": None,
                                  "model_error": [], "seed": 0}
    assert data["starts"]["count"] == 3 and data["starts"]["step"] == [0.2, 0.2, 0.2]
    assert len(data["arms"]) == 2
    for arm in data["arms"]:
        assert set(arm) == ARM_KEYS
        assert set(arm["settling_time"]) == STAT_KEYS | {"settled"} and set(arm["overshoot"]) == STAT_KEYS
        assert 0 <= arm["saturated"] <= 1 and 0 <= arm["tracking_saturated"] <= 1
        # no torque exceeds saha3's effort limits (60, 60, 30 N m): saturation is on
        assert all(peak <= limit + 1e-9 for peak, limit in zip(arm["peak_torque"], [60, 60, 30], strict=True))
        assert all(len(arm[key]) == 3 for key in ("rms_error", "peak_error", "peak_torque"))
        assert all(0 <= rms <= peak for rms, peak in zip(arm["rms_error"], arm["peak_error"], strict=True))
        assert arm["controller_ops"] == 5 * 3  # PD: 2n multiplications, 3n additions, no model
        assert arm["controller_time_us"] > 0
    original, simplified = data["arms"]
    # The design's GIM diagonal is constant (Pinocchio, here), so its PD poles do not move.
    ref = PinReference(dynsimp.load(str(design)))
    diagonals = [np.diagonal(ref.gim(q)) for q in np.random.default_rng(0).uniform(-1.5, 1.5, (20, 3))]
    assert np.ptp(diagonals, axis=0).max() < 1e-9
    assert simplified["pole_spread"] < 1e-6 < original["pole_spread"]
    for name in ("tracking_error", "torque"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert "<svg" in (out / f"{name}.svg").read_text()[:500]


def test_existing_plots_are_kept_without_force(tmp_path):
    (tmp_path / "torque.svg").write_text("mine")
    result = invoke("simulate", "planar2r", "--duration", "0.1", "--out", str(tmp_path))
    assert result.exit_code == 2
    assert "torque.svg exists" in error_text(result)
    assert (tmp_path / "torque.svg").read_text() == "mine"
    result = invoke("simulate", "planar2r", "--duration", "0.1", "--out", str(tmp_path), "--force")
    assert result.exit_code == 0, error_text(result)
    assert (tmp_path / "torque.svg").read_text() != "mine"


def test_a_csv_reference_is_followed_and_a_bad_one_is_exit_2(tmp_path):
    good = tmp_path / "ref.csv"
    good.write_text("t,q1,q2\n0,0,0\n0.2,0.1,0.1\n0.4,0.2,0.0\n")
    result = invoke("simulate", "planar2r", "--trajectory", str(good), "--json")
    assert result.exit_code == 0, error_text(result)
    data = json.loads(result.stdout)
    assert data["trajectory"] == str(good) and data["duration"] == 0.4
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,q2\n0,0,0\n0.2,0.1,x\n")
    result = invoke("simulate", "planar2r", "--trajectory", str(bad))
    assert result.exit_code == 2
    message = error_text(result).strip()
    assert message.count("\n") == 0
    assert str(bad) in message and "line 3" in message and "q2" in message


@pytest.mark.parametrize(
    ("args", "piece"),
    [
        (["--controller", "lqr"], "--controller must be one of"),
        (["--duration", "0"], "--duration must be between 0.001 and 600 s"),
        (["--compare", "planar2r"], "joints"),
        (["--rate", "0"], "--rate must be a positive"),
        (["--noise", "-1"], "--noise must be"),
        (["--model-error", "mass=10"], "P%"),
        (["--starts", "0"], "--starts must be at least 1"),
    ],
)
def test_bad_options_are_exit_2(args, piece):
    result = invoke("simulate", "saha3", *args)
    assert result.exit_code == 2
    assert piece in error_text(result)


def test_computed_torque_is_cheaper_on_the_design_and_both_track(design):
    result = invoke("simulate", "saha3", "--controller", "computed-torque", "--compare", str(design), "--json",
                    "--starts", "2", "--rate", "4000")
    assert result.exit_code == 0, error_text(result)
    original, simplified = json.loads(result.stdout)["arms"]
    for arm in (original, simplified):
        # the arm's own model, the 2 s move within the limits: only the hold over 0.25 ms is left
        assert max(arm["peak_error"]) < 1e-4 and arm["tracking_saturated"] == 0.0
        assert arm["pole_spread"] == 0.0
    n = 3
    # The design's inverse dynamics is M v with a constant M: at most n^2 products and n(n-1) sums,
    # after the servo law's 2n products and 4n sums.
    assert simplified["controller_ops"] <= 2 * n + 4 * n + n * n + n * (n - 1) < original["controller_ops"]


def test_tables_say_how_each_figure_was_measured():
    result = invoke("simulate", "planar2r", "--controller", "pd-gravity", "--duration", "0.2", "--starts", "2")
    assert result.exit_code == 0, error_text(result)
    for piece in ("tracking per joint", "per arm", "step responses from 2 starts", "How measured", "every 1 ms",
                  "Runge-Kutta", "within 2% of the step", "dynsimp.codegen"):
        assert piece in result.stdout


def test_the_design_responds_the_same_from_every_start_and_the_original_does_not(design):
    """The default run with --compare: 20 starts. saha3 made invariant and balanced has a constant
    GIM and no gravity, so under PD its error obeys one linear ODE from every start (the closed
    form of a second-order system is checked in test_control_conditions.py): the spread is zero.
    The original's inertia changes across the workspace, so one set of gains cannot fit it."""
    result = invoke("simulate", "saha3", "--compare", str(design), "--json")
    assert result.exit_code == 0, error_text(result)
    data = json.loads(result.stdout)
    assert data["starts"]["count"] == 20
    rows = {(r["arm"] == data["arms"][1]["name"], r["controller"]): r for r in data["separation"]}
    design_pd, original_gravity = rows[True, "pd"], rows[False, "pd-gravity"]
    assert design_pd["settling_time"]["settled"] == 1.0 and original_gravity["settling_time"]["settled"] == 1.0
    assert design_pd["settling_time"]["spread"] == 0.0 and design_pd["overshoot"]["spread"] < 1e-9
    assert original_gravity["settling_time"]["spread"] > 0.05 and original_gravity["overshoot"]["spread"] > 0.01
    # plain PD on the original also carries gravity: it does not reach a 2% band of the step
    assert rows[False, "pd"]["settling_time"]["settled"] < 1.0
    assert rows[True, "computed-torque"]["model"] == "constant"
    assert rows[True, "computed-torque"]["settling_time"]["spread"] == 0.0
    assert data["arms"][1]["settling_time"] == design_pd["settling_time"]  # the arm's row: its --controller
    text = invoke("simulate", "saha3", "--compare", str(design), "--starts", "3").stdout
    assert "Where the gain comes from" in text and "gravity compensation" in text
