"""Strike-space policies: learn the task-space strike, execute it through the arm model."""

import json

import numpy as np
import pytest
import torch

from evaluation.controllers import Observation, PolicyController
from evaluation.rollout import run_trial
from pipeline.dataset.layout import ENV_KEY, IMAGE_KEY, ONSET_INDEX, STATE_KEY
from pipeline.sim.scene import Scene
from pipeline.sim.world import ChimeWorld
from training.data import SegmentSamples
from training.policies.segment_config import REFINE_LEAD_S
from training.trainer import TrainConfig, train

SMALL = {"image_size": 64, "swin_dim": 16, "dense_growth": 8, "model_dim": 32, "cond_dim": 32, "fusion_dim": 64}
STRIKE = {"action_space": "strike", "horizon": 1, "n_action_steps": 1}


def test_strike_samples_serve_the_strike_vector_as_action(built_dataset):
    root, _ = built_dataset
    samples = SegmentSamples(root, "train", 1, "keyframe", action_key="action.strike")
    batch = samples.batch([0])
    assert batch["action"].shape == (1, 8) and batch["action.joints"].shape == (1, 1, 12)
    assert batch["action"][0, 0].abs() == 1.0  # the arm sign
    with pytest.raises(ValueError, match="no feature 'action.nope'"):
        SegmentSamples(root, "train", 1, "keyframe", action_key="action.nope")


def test_strike_space_needs_a_one_step_keyframe_config(built_dataset, tmp_path):
    with pytest.raises(ValueError, match="action_space 'strike' needs horizon"):
        train(built_dataset[0], tmp_path / "x", TrainConfig(steps=1, overrides={**SMALL, "horizon": 32}), progress=False)
    with pytest.raises(ValueError, match="action_space: expected one of"):
        train(built_dataset[0], tmp_path / "x", TrainConfig(steps=1, overrides={**SMALL, "action_space": "torques"}), progress=False)


def test_a_strike_space_gmp_fits_its_demonstrations_and_executes_them_as_joint_segments(
    built_dataset, tmp_path, world_config, teleop_config, ablation_scenarios
):
    root, _ = built_dataset
    config = TrainConfig(
        steps=200,
        batch_size=4,
        val_every=200,
        checkpoint_every=200,
        warmup_steps=10,
        threads=2,
        overrides={**SMALL, **STRIKE, "optimizer_lr": 2e-3, "optimizer_weight_decay": 0.0},
    )
    train(root, tmp_path / "gmp", config, progress=False)
    assert json.loads((tmp_path / "gmp" / "model" / "config.json").read_text())["action_space"] == "strike"
    controller = PolicyController(tmp_path / "gmp", teleop=teleop_config)
    assert controller.action_space == "strike" and controller.horizon == teleop_config.horizon_steps
    samples = SegmentSamples(root, "train", teleop_config.horizon_steps, "keyframe")
    errors = []
    with ChimeWorld(world_config, Scene.nominal(7)) as world:
        for i in range(len(samples)):
            sample = samples.batch([i])
            frame = (sample[IMAGE_KEY][0].permute(1, 2, 0) * 255.0).round().to(torch.uint8).numpy()
            with pytest.raises(RuntimeError, match="needs begin"):
                PolicyController(tmp_path / "gmp", teleop=teleop_config).act(
                    Observation(frame, sample[STATE_KEY][0].numpy(), sample[ENV_KEY][0].numpy())
                )
            controller.begin(world, None)
            segment = controller.act(Observation(frame, sample[STATE_KEY][0].numpy(), sample[ENV_KEY][0].numpy()))
            assert segment.shape == (teleop_config.horizon_steps, 12)
            errors.append(np.abs(segment - sample["action"][0].numpy()).max())
    assert max(errors) < 0.15, errors  # the rendered strike follows the demonstrated segment after fitting
    row, _, _ = run_trial(world_config, teleop_config, ablation_scenarios[0], controller)
    assert row.calls == 1 and row.controller == "gmp"


def test_auxiliary_targets_are_the_recorded_rack_pose_and_camera_jitter(built_dataset):
    import pyarrow.parquet as pq

    from training.data import AUX_CAMERA_KEY, AUX_POSE_KEY

    root, _ = built_dataset
    samples = SegmentSamples(root, "train", 1, "keyframe", action_key="action.strike", aux_pose=True)
    batch = samples.batch([0])
    assert batch[AUX_POSE_KEY].shape == (1, 4) and batch[AUX_CAMERA_KEY].shape == (1, 6)
    episode = int(batch["episode_index"][0])
    side = {
        int(r["episode_index"]): json.loads(r["scene_json"]) for r in pq.read_table(root / "meta" / "copolicy_episodes.parquet").to_pylist()
    }
    scene = side[episode]
    expected = [v / 0.008 for v in scene["camera_offset_m"]] + [v / 0.015 for v in scene["camera_lookat_offset_m"]]
    assert np.allclose(batch[AUX_CAMERA_KEY][0].numpy(), expected, atol=1e-5)
    assert np.abs(batch[AUX_CAMERA_KEY]).max() <= 1.0 + 1e-5  # the jitter's own ranges scale it to [-1, 1]
    assert AUX_CAMERA_KEY not in SegmentSamples(root, "train", 1, "keyframe", action_key="action.strike").batch([0])


def test_the_camera_read_out_trains_with_the_policy_and_only_when_asked(built_dataset, tmp_path):
    root, _ = built_dataset
    config = TrainConfig(
        steps=3,
        batch_size=2,
        val_every=3,
        checkpoint_every=3,
        warmup_steps=1,
        overrides={**SMALL, **STRIKE, "aux_pose_weight": 1.0, "aux_camera_weight": 0.5},
    )
    metrics = train(root, tmp_path / "both", config, progress=False)
    assert metrics["final_val_loss"] is not None
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    from training.trainer import build_policy, preprocess

    policy, pre, _, _ = build_policy(config, LeRobotDatasetMetadata("copolicy/chime", root=root))
    samples = SegmentSamples(root, "train", 1, "keyframe", action_key="action.strike", aux_pose=True)
    batch = preprocess(pre, samples.batch([0, 1]))
    loss, info = policy.forward(batch)
    assert {"aux_pose_mse", "aux_camera_mse"} <= set(info)
    alone, _ = policy.forward({k: v for k, v in batch.items() if not k.startswith("aux.")})
    assert float(loss) == pytest.approx(float(alone) + info["aux_pose_mse"] + 0.5 * info["aux_camera_mse"], rel=1e-4)
    plain, _, _, _ = build_policy(
        TrainConfig(overrides={**SMALL, **STRIKE, "aux_pose_weight": 0.0}), LeRobotDatasetMetadata("copolicy/chime", root=root)
    )
    assert plain.aux_camera is None and plain.aux_pose is None


def test_perception_batches_carry_frames_and_the_scenes_own_targets(perception_set):
    from pipeline.dataset.perception import read_perception_set
    from training.data import AUX_CAMERA_KEY, AUX_POSE_KEY, PerceptionSamples, camera_pose_target, rack_pose_target

    samples = PerceptionSamples(perception_set, IMAGE_KEY)
    frames, scenes = read_perception_set(perception_set)
    batch = samples.batch([4, 1])
    assert len(samples) == 6 and batch[IMAGE_KEY].shape == (2, 3, frames.shape[1], frames.shape[2])
    assert torch.equal((batch[IMAGE_KEY][0] * 255).round().to(torch.uint8), torch.from_numpy(frames[4]).permute(2, 0, 1))
    assert torch.equal(batch[AUX_POSE_KEY][1], rack_pose_target(scenes[1])) and torch.equal(
        batch[AUX_CAMERA_KEY][0], camera_pose_target(scenes[4])
    )


def test_the_perception_loss_trains_the_read_outs_only_when_asked(built_dataset, perception_set, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    from training.data import PerceptionSamples
    from training.trainer import build_policy

    root, _ = built_dataset
    overrides = {**SMALL, **STRIKE, "aux_pose_weight": 2.0, "aux_camera_weight": 0.5}
    config = TrainConfig(steps=3, batch_size=2, val_every=3, checkpoint_every=3, warmup_steps=1, perception_batch=3, overrides=overrides)
    with pytest.raises(ValueError, match="--perception DIR"):
        train(root, tmp_path / "missing", config, progress=False)
    metrics = train(root, tmp_path / "with", config, progress=False, perception=perception_set)
    assert metrics["perception_scenes"] == 6
    without = train(
        root, tmp_path / "without", TrainConfig(**{**config.__dict__, "perception_batch": 0}), progress=False, perception=perception_set
    )
    assert without["perception_scenes"] == 0 and without["final_train_loss"] != metrics["final_train_loss"]
    policy, _, _, _ = build_policy(config, LeRobotDatasetMetadata("copolicy/chime", root=root))
    loss, info = policy.perception_loss(PerceptionSamples(perception_set, IMAGE_KEY).batch([0, 1, 2]))
    assert loss.item() == pytest.approx(2.0 * info["perception_aux_pose_mse"] + 0.5 * info["perception_aux_camera_mse"], rel=1e-5)
    plain, _, _, _ = build_policy(
        TrainConfig(overrides={**SMALL, **STRIKE, "aux_pose_weight": 0.0}), LeRobotDatasetMetadata("copolicy/chime", root=root)
    )
    with pytest.raises(ValueError, match="needs an auxiliary read-out of the scene"):
        plain.perception_loss(PerceptionSamples(perception_set, IMAGE_KEY).batch([0]))
    with pytest.raises(ValueError, match="perception_batch must be >= 0"):
        TrainConfig(perception_batch=-1)


def test_refine_samples_are_every_frame_of_the_approach_with_the_episodes_strike(built_dataset):
    root, _ = built_dataset
    keyframes = SegmentSamples(root, "train", 1, "keyframe", action_key="action.strike")
    refine = SegmentSamples(root, "train", 1, "refine", action_key="action.strike", refine_lead_s=0.3)
    assert len(refine) > 3 * len(keyframes)
    batch = refine.batch(list(range(len(refine))))
    assert (batch[ENV_KEY][:, ONSET_INDEX] >= 0.3).all()
    for episode in batch["episode_index"].unique():
        labels = batch["action"][batch["episode_index"] == episode]
        assert torch.equal(labels, labels[:1].expand_as(labels))  # one strike label per episode
    later = SegmentSamples(root, "train", 1, "refine", action_key="action.strike", refine_lead_s=0.6)
    assert 0 < len(later) < len(refine)


def test_refine_needs_the_strike_action_space(built_dataset, tmp_path):
    with pytest.raises(ValueError, match="mode 'refine' re-renders a strike"):
        train(
            built_dataset[0],
            tmp_path / "x",
            TrainConfig(steps=1, overrides={**SMALL, "action_space": "joints", "horizon": 32, "n_action_steps": 32, "mode": "refine"}),
            progress=False,
        )


@pytest.mark.heavy
def test_a_refine_policy_re_predicts_on_each_approach_frame_then_holds_its_last_strike(
    built_dataset, tmp_path, world_config, teleop_config, ablation_scenarios
):
    config = TrainConfig(steps=2, batch_size=2, val_every=2, checkpoint_every=2, threads=2, overrides={**SMALL, **STRIKE, "mode": "refine"})
    train(built_dataset[0], tmp_path / "refine", config, progress=False)
    controller = PolicyController(tmp_path / "refine", teleop=teleop_config)
    assert controller.mode == "refine" and controller.n_action_steps == 1
    forward = []
    predict = controller.predict
    controller.predict = lambda observation: forward.append(float(observation.env_state[ONSET_INDEX])) or predict(observation)
    scenario = ablation_scenarios[0]
    row, _, _ = run_trial(world_config, teleop_config, scenario, controller)
    dt = 1.0 / world_config.physics.control_hz
    expected = [
        scenario.onset_s - k * dt for k in range(teleop_config.horizon_steps) if k == 0 or scenario.onset_s - k * dt >= REFINE_LEAD_S
    ]
    assert row.calls == teleop_config.horizon_steps  # one act() a tick; forward passes only on the approach
    assert np.allclose(forward, expected, atol=1e-5) and len(forward) > 1
