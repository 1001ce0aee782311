import json

import numpy as np
import pytest

from evaluation.openloop import compare_segments, striking_arm


def _segment(arm: str, amplitude: float, steps: int = 8) -> np.ndarray:
    seg = np.zeros((steps, 12))
    joints = slice(0, 6) if arm == "left" else slice(6, 12)
    seg[:, joints] = np.linspace(0.0, amplitude, steps)[:, None]
    return seg


def test_the_striking_arm_is_the_one_that_moves():
    assert striking_arm(_segment("left", 0.8)) == "left" and striking_arm(_segment("right", 0.3)) == "right"


def test_a_perfect_copy_and_an_input_blind_prediction_are_told_apart():
    demos = [_segment("left", 0.5), _segment("right", 0.9), _segment("left", 1.2), _segment("right", 0.4)]
    perfect = compare_segments(demos, demos)
    assert perfect["rmse_rad"]["median"] == 0.0 and perfect["input_sensitivity"] == pytest.approx(1.0) and perfect["arm_agreement"] == 1.0
    blind = compare_segments([_segment("left", 0.6)] * 4, demos)  # the same segment whatever the input
    assert blind["input_sensitivity"] == 0.0 and blind["arm_agreement"] == 0.5 and blind["rmse_rad"]["median"] > 0.1
    halved = compare_segments([d * 0.5 for d in demos], demos)  # half the demonstrations' spread
    assert halved["input_sensitivity"] == pytest.approx(0.5)


def test_segments_of_different_lengths_are_compared_on_the_common_steps_and_bad_pairs_rejected():
    out = compare_segments([_segment("left", 1.0, 4)], [_segment("left", 1.0, 8)])
    assert out["steps"] == 4 and out["n"] == 1
    with pytest.raises(ValueError, match="equally many"):
        compare_segments([_segment("left", 1.0)], [])


def test_openloop_cli_checks_a_real_checkpoint_on_its_dataset(tiny_checkpoint, built_dataset, tmp_path, capsys):
    from copolicy.cli import main

    out = tmp_path / "openloop.json"
    assert (
        main(
            [
                "openloop",
                "--checkpoint",
                str(tiny_checkpoint),
                "--dataset",
                str(built_dataset[0]),
                "--split",
                "train",
                "--approach",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    result = json.loads(out.read_text())
    assert result["policy"] == "gmp" and result["n"] >= 1 and result["steps"] == 32
    assert np.isfinite(result["rmse_rad"]["median"]) and 0.0 <= result["arm_agreement"] <= 1.0
    assert (
        len(result["touch_error_mm"]["per_sample"]) == result["n"] and result["touch_error_mm"]["median"] >= 0.0
    )  # a strike-space checkpoint
    p10, p50, p90 = result["touch_error_mm"]["signed_p10_p50_p90"]
    assert p10 <= p50 <= p90 and 0.0 <= result["touch_error_mm"]["inside_share"] <= 1.0 and abs(p50) <= result["touch_error_mm"]["p90"]
    assert set(result["perception"]) == {"rack_horizontal_mm", "rack_height_mm", "rack_yaw_deg"}  # its rack-pose read-out, no camera one
    assert all(v >= 0.0 for v in result["perception"].values())
    by_lead = result["touch_error_by_lead_mm"]  # every approach frame of the split, binned by its lead time before contact
    assert list(by_lead)[0] == "0.3-0.4s" and sum(b["n"] for b in by_lead.values()) > result["n"]
    assert all(b["median"] >= 0.0 for b in by_lead.values() if b["n"])
    printed = capsys.readouterr().out
    assert "openloop: gmp on train" in printed and "touch point by lead time 0.3-0.4s" in printed


def test_read_out_errors_are_measured_against_the_recorded_scene_in_physical_units():
    from evaluation.openloop import read_out_errors

    scene = {
        "rack_offset_m": [0.01, -0.02, 0.005],
        "rack_yaw_deg": 3.0,
        "camera_offset_m": [0.001, 0.0, -0.002],
        "camera_lookat_offset_m": [0.0, 0.01, 0.0],
    }
    exact = {"aux.rack_pose": np.array([0.01, -0.02, 0.005, 3.0]), "aux.camera_pose": np.array([0.001, 0.0, -0.002, 0.0, 0.01, 0.0])}
    assert all(v == pytest.approx(0.0, abs=1e-9) for v in read_out_errors(exact, scene).values())
    off = {"aux.rack_pose": np.array([0.013, -0.016, 0.003, 1.0]), "aux.camera_pose": np.array([0.004, 0.0, -0.002, 0.0, 0.01, 0.006])}
    errors = read_out_errors(off, scene)
    assert (
        errors["rack_horizontal_mm"] == pytest.approx(5.0)
        and errors["rack_height_mm"] == pytest.approx(2.0)
        and errors["rack_yaw_deg"] == pytest.approx(2.0)
    )
    assert errors["camera_position_mm"] == pytest.approx(1.0) and errors["camera_lookat_mm"] == pytest.approx(2.0)
    assert read_out_errors({}, scene) == {}


def test_the_touch_error_is_zero_for_the_demonstrated_strike_and_grows_with_a_miss(world_config, teleop_config):
    from evaluation.openloop import touch_error_m
    from pipeline.sim.scene import Scene
    from tests.helpers import make_world

    world, operator = make_world(world_config, Scene.nominal(7), teleop_config)
    with world:
        plan = operator.plan_strike(3, "right", "swing_left", jitter=False)
        tip = plan.target.tip_touch_m
        assert abs(touch_error_m(tip, world, 3)) < 1e-6
        assert touch_error_m(tip - 0.01 * plan.target.travel_dir, world, 3) > 0.009  # 1 cm short of the tube
        assert touch_error_m(tip, world, 4) > 0.03  # aimed at the neighbour
