"""The perception diagnostic (evaluation/perception_probe.py): the probe, the verdicts, the command."""

import json

import numpy as np
import pytest

from evaluation.config import ProbeConfig
from evaluation.perception_probe import VERDICTS, SlotProbe, nearest_tube, perception_table, probe_scene
from pipeline.sim.config import MAX_TUBES, WorldConfig


def test_the_slot_probe_recovers_a_linear_encoding_and_skips_empty_slots():
    rng = np.random.default_rng(0)
    n, d = 300, 24
    xy = np.full((n, MAX_TUBES, 2), np.nan)
    xy[:, :3] = rng.uniform(-0.2, 0.2, (n, 3, 2))  # slots 0-2 always hold a tube, the rest never
    mixing = rng.normal(size=(6, d))
    features = xy[:, :3].reshape(n, 6) @ mixing + 0.001 * rng.normal(size=(n, d))
    probe = SlotProbe(ProbeConfig(fit_scenes=n)).fit(features, xy, np.random.default_rng(1))
    assert sorted(probe.weights) == [0, 1, 2] and probe.predict(features[0], 5) is None
    assert max(probe.cv_error_mm.values()) < 5.0  # a linear code is found to millimetres
    assert np.linalg.norm(probe.predict(features[7], 1) - xy[7, 1]) < 0.005
    noise = SlotProbe(ProbeConfig(fit_scenes=n)).fit(rng.normal(size=(n, d)), xy, np.random.default_rng(1))
    assert min(noise.cv_error_mm.values()) > 50.0  # features that carry nothing give a probe that finds nothing


def test_nearest_tube_and_probe_scenes_come_from_the_training_layout_family():
    tubes = np.array([[0.4, 0.1], [0.4, 0.0], [0.4, -0.1]])
    assert nearest_tube(np.array([0.42, 0.04]), tubes) == 1
    world = WorldConfig()  # layouts off for collection: the probe still fits on the layout family
    scenes = [probe_scene(world, 0, i) for i in range(20)]
    assert all(s.layout is not None for s in scenes) and len({len(s.layout.notes) for s in scenes}) > 1
    assert probe_scene(world, 0, 3) == scenes[3]


def test_bad_probe_configs_are_refused():
    with pytest.raises(ValueError, match="fit_scenes"):
        ProbeConfig(fit_scenes=4, folds=5)
    with pytest.raises(ValueError, match="ridge_alphas"):
        ProbeConfig(ridge_alphas=(0.0,))


def test_the_diagnostic_runs_on_a_real_checkpoint_through_the_cli(tiny_checkpoint, tmp_path, capsys):
    from copolicy.cli import main

    params = tmp_path / "params.yaml"
    params.write_text("perception_probe: {fit_scenes: 12, folds: 3}\n")
    out = tmp_path / "probe"
    args = ["diagnose", "perception", "--checkpoint", str(tiny_checkpoint), "--trials", "3", "--params", str(params)]
    assert main([*args, "--out", str(out), "--no-progress"]) == 0
    result = json.loads((out / "perception.json").read_text())
    assert result["probe"]["fit_scenes"] == 12 and len(result["trials"]) == 3
    for row in result["trials"]:
        assert row["verdict"] in VERDICTS and 0 <= row["aim_tube"] < row["n_tubes"]
        assert (row["verdict"] == "aimed") == (row["aim_tube"] == row["target_tube"])
    group = result["groups"]["pentatonic-rack"]  # the generalisation suite's first trials: the held-out 5-tube rack
    assert group["n"] == 3 and not group["trained_layout"] and sum(group["verdicts"].values()) == 3
    assert "pentatonic-rack | held out | 3" in (out / "perception.md").read_text() == perception_table(result)
    assert "Perception diagnostic" in capsys.readouterr().out
    assert main([*args, "--out", str(tmp_path), "--no-progress"]) == 2  # a folder it does not own is refused
