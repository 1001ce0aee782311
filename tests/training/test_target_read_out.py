"""The planned-tube read-out: its target is where the planned note's tube hangs in the simulated
world, and it reads the image feature with the planned slot's own map (issue #36)."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pyarrow.parquet as pq
import pytest
import torch

from pipeline.dataset.layout import ENV_KEY
from pipeline.sim.config import MAX_TUBES, LayoutConfig
from pipeline.sim.layouts import world_for_layout
from pipeline.sim.scene import sample_scene
from pipeline.sim.world import ChimeWorld
from training.data import AUX_TARGET_KEY, SegmentSamples, target_tube_target
from training.policies.read_outs import PlannedTubeReadOut, planned_slot
from training.trainer import TrainConfig, build_policy, preprocess

SMALL = {"image_size": 64, "swin_dim": 16, "dense_growth": 8, "model_dim": 32, "cond_dim": 32, "fusion_dim": 64}
STRIKE = {"action_space": "strike", "horizon": 1, "n_action_steps": 1}


@pytest.mark.parametrize("layouts", [None, LayoutConfig(enabled=True)], ids=["fixed rack", "drawn layout"])
def test_the_target_is_where_the_simulator_hangs_the_planned_tube(world_config, layouts):
    for seed in range(4):
        scene = sample_scene(world_config.rack, world_config.randomization, 0.0, np.random.default_rng(seed), layouts)
        world = ChimeWorld(world_config, scene)
        mujoco.mj_forward(world.model, world.data)
        rack = world_for_layout(world_config, scene.layout).rack
        nominal = np.asarray(world_config.rack.position_m)
        for tube in range(len(rack.notes)):
            record = {"target_tube": tube, "notes": list(rack.notes), "rack_spacing_m": rack.spacing_m, "scene": scene.to_dict()}
            hung = world.data.body(f"tube{tube}").xpos[:2] - nominal[:2]  # the tube's top (its ball joint), m
            assert np.allclose(target_tube_target(record).numpy() * 0.1, hung, atol=1e-6), (seed, tube)


def test_demonstration_batches_carry_the_planned_tubes_target(built_dataset):
    root, _ = built_dataset
    batch = SegmentSamples(root, "train", 1, "keyframe", action_key="action.strike", aux_pose=True).batch([0, 1])
    rows = {int(r["episode_index"]): r for r in pq.read_table(root / "meta" / "copolicy_episodes.parquet").to_pylist()}
    for i, episode in enumerate(batch["episode_index"].tolist()):
        record = {**rows[episode], "scene": json.loads(rows[episode]["scene_json"])}
        assert torch.equal(batch[AUX_TARGET_KEY][i], target_tube_target(record))
        assert int(batch[ENV_KEY][i, : len(record["notes"])].argmax()) == record["target_tube"]


def test_each_row_is_read_by_its_planned_slots_map_only():
    torch.manual_seed(0)
    read_out = PlannedTubeReadOut(feature_dim=5, dim=2)
    h, slot = torch.randn(3, 5), torch.tensor([0, 7, 0])
    guess = read_out(h, slot)
    for row in range(3):
        assert torch.allclose(guess[row], read_out.weight[slot[row]] @ h[row] + read_out.bias[slot[row]], atol=1e-6)
    guess.sum().backward()
    touched = [s for s in range(MAX_TUBES) if read_out.weight.grad[s].abs().sum() > 0]
    assert touched == [0, 7]  # the unplanned slots' maps are not trained by these rows
    standardised = torch.zeros(2, 53)
    standardised[:, :MAX_TUBES] = -0.4
    standardised[0, 3], standardised[1, 6] = 2.1, 0.9  # a one-hot after per-entry standardisation
    assert planned_slot({ENV_KEY: standardised}).tolist() == [3, 6]
    assert planned_slot({ENV_KEY: standardised[:, None]}).tolist() == [3, 6]  # with an observation time axis


def test_the_read_out_adds_its_weighted_error_to_the_policy_loss_only_when_asked(built_dataset):
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    root, _ = built_dataset
    meta = LeRobotDatasetMetadata("copolicy/chime", root=root)
    config = TrainConfig(overrides={**SMALL, **STRIKE, "aux_pose_weight": 1.0, "aux_target_weight": 3.0})
    policy, pre, _, _ = build_policy(config, meta)
    samples = SegmentSamples(root, "train", 1, "keyframe", action_key="action.strike", aux_pose=True)
    batch = preprocess(pre, samples.batch([0, 1]))
    loss, info = policy.forward(batch)
    alone, _ = policy.forward({k: v for k, v in batch.items() if not k.startswith("aux.")})
    assert float(loss) == pytest.approx(float(alone) + info["aux_pose_mse"] + 3.0 * info["aux_target_mse"], rel=1e-4)
    plain, _, _, _ = build_policy(TrainConfig(overrides={**SMALL, **STRIKE}), meta)
    assert plain.aux_target is None


@pytest.mark.parametrize("name", ["gmp", "bc_resnet", "bc_tokens", "diffusion", "act", "gp2e"])
def test_every_compared_policy_can_train_the_read_out_on_equal_terms(built_dataset, name):
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    root, _ = built_dataset
    torch.manual_seed(0)
    policy, pre, _, config = build_policy(
        TrainConfig(policy=name, overrides={"aux_target_weight": 1.0}), LeRobotDatasetMetadata("copolicy/chime", root=root)
    )
    samples = SegmentSamples(
        root, "train", config.horizon, config.mode, config.observation_delta_indices, action_key=config.action_key, aux_pose=True
    )
    batch = preprocess(pre, samples.batch([0, 1]))
    loss, info = policy.forward(batch)
    loss.backward()
    assert info["aux_target_mse"] > 0 and policy.aux_target.weight.grad.abs().sum() > 0, name
