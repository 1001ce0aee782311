"""The comparison's baselines on equal terms: Diffusion Policy and ACT over the task-space strike,
the same read-outs for every image policy, and the trainer's EMA for a policy that asks."""

import json

import pytest
import torch
from safetensors.torch import load_file

from evaluation.controllers import Observation, PolicyController
from pipeline.dataset.layout import ENV_KEY, IMAGE_KEY, STATE_KEY
from pipeline.sim.scene import Scene
from pipeline.sim.world import ChimeWorld
from tests.helpers import train_killed_after_checkpoint
from training.data import PerceptionSamples, SegmentSamples
from training.ema import EMASchedule, WeightAverage, ema_schedule
from training.registry import policy_spec
from training.trainer import TrainConfig, build_policy, preprocess, train

DP_SMALL = {"down_dims": [32, 64], "diffusion_step_embed_dim": 32, "spatial_softmax_num_keypoints": 8}
ACT_SMALL = {"dim_model": 64, "n_heads": 4, "dim_feedforward": 128, "n_encoder_layers": 1, "n_vae_encoder_layers": 1, "latent_dim": 8}
GMP_SMALL = {"image_size": 64, "swin_dim": 16, "dense_growth": 8, "model_dim": 32, "cond_dim": 32, "fusion_dim": 64}
SMALL = {
    "diffusion": DP_SMALL,
    "act": ACT_SMALL,
    "gmp": GMP_SMALL,
    "bc_resnet": {},
    "bc_tokens": {"image_size": 64},
    "gp2e": {"image_size": 64, "token_dim": 32, "token_layers": 1, "fusion_dim": 32},
}
COMPARISON = tuple(SMALL)  # every image policy of the striking table


def _meta(root):
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    return LeRobotDatasetMetadata("copolicy/chime", root=root)


def _strike_batch(root, policy_config, pre):
    samples = SegmentSamples(
        root, "train", policy_config.horizon, "keyframe", policy_config.observation_delta_indices, action_key="action.strike", aux_pose=True
    )
    return preprocess(pre, samples.batch(list(range(len(samples)))))


@pytest.mark.parametrize("name", COMPARISON)
def test_every_image_policy_learns_the_strike_with_the_same_read_out_weight(name):
    spec = policy_spec(name)
    assert spec.overrides["aux_pose_weight"] == policy_spec("gmp").overrides["aux_pose_weight"] == 10.0
    assert spec.overrides.get("action_space", "strike") == "strike"
    assert policy_spec("diffusion_joints").overrides["action_space"] == "joints"  # the representation ablation keeps the dense segment


@pytest.mark.parametrize("name", COMPARISON)
def test_each_read_out_takes_its_gradient_into_the_image_encoder_on_a_perception_batch(built_dataset, perception_set, name):
    policy, _, _, config = build_policy(TrainConfig(policy=name, overrides=SMALL[name]), _meta(built_dataset[0]))
    assert [h[0] for h in policy.aux_heads()] == ["aux_pose"] and policy.aux_heads()[0][3] == 10.0
    loss, info = policy.perception_loss(PerceptionSamples(perception_set, IMAGE_KEY).batch([0, 1, 2]))
    assert loss.item() == pytest.approx(10.0 * info["perception_aux_pose_mse"], rel=1e-5)
    loss.backward()
    grads = {n: p.grad for n, p in policy.named_parameters() if p.grad is not None and p.grad.abs().sum() > 0}
    assert any(n.startswith(("diffusion.rgb_encoder", "model.backbone", "encoder", "stem")) for n in grads), sorted(grads)[:5]


def test_diffusion_over_the_strike_tiles_its_target_and_reads_back_one_strike(built_dataset):
    root, _ = built_dataset
    policy, pre, post, config = build_policy(TrainConfig(policy="diffusion", overrides=DP_SMALL), _meta(root))
    assert type(config).__name__ == "CopolicyDiffusionConfig" and config.action_space == "strike" and config.action_key == "action.strike"
    assert (config.horizon, config.n_action_steps, tuple(config.down_dims)) == (4, 4, (32, 64)) and config.num_inference_steps == 100
    assert config.ema_power == 0.75 and config.use_group_norm and config.pretrained_backbone_weights is None
    batch = _strike_batch(root, config, pre)
    loss, info = policy.forward(batch)
    assert torch.isfinite(loss) and loss.item() == pytest.approx(info["diffusion_loss"] + 10.0 * info["aux_pose_mse"], rel=1e-4)
    tiled = policy._tiled(batch)
    assert tiled["action"].shape == (len(batch["action"]), 4, 8) and not tiled["action_is_pad"].any()
    assert torch.equal(tiled["action"][:, 3], batch["action"])
    policy.eval()
    torch.manual_seed(0)
    strike = policy.predict_action_chunk(batch)
    assert strike.shape == (len(batch["action"]), 1, 8) and strike.abs().max() <= 1.0 + 1e-6  # DDPM clips to the min-max range
    with pytest.raises(ValueError, match="n_action_steps = horizon"):
        type(config)(device="cpu", horizon=4, n_action_steps=2, down_dims=(64, 128))


def test_act_over_the_strike_trains_from_scratch_with_group_norm(built_dataset):
    from torchvision.ops.misc import FrozenBatchNorm2d

    root, _ = built_dataset
    policy, pre, _, config = build_policy(TrainConfig(policy="act", overrides=ACT_SMALL), _meta(root))
    assert (config.chunk_size, config.n_action_steps, config.horizon, config.action_key) == (1, 1, 1, "action.strike")
    assert config.pretrained_backbone_weights is None and config.backbone_norm == "group"
    norms = [m for m in policy.model.backbone.modules() if isinstance(m, (FrozenBatchNorm2d, torch.nn.GroupNorm))]
    assert norms and all(isinstance(m, torch.nn.GroupNorm) and m.weight.requires_grad for m in norms)
    batch = _strike_batch(root, config, pre)
    policy.train()
    loss, info = policy.forward(batch)
    assert {"l1_loss", "kld_loss", "aux_pose_mse"} <= set(info)
    assert loss.item() == pytest.approx(info["l1_loss"] + 10.0 * info["kld_loss"] + 10.0 * info["aux_pose_mse"], rel=1e-4)
    policy.eval()
    val_loss, val_info = policy.forward({k: v for k, v in batch.items() if not k.startswith("aux.")})
    assert "kld_loss" not in val_info and val_loss.item() == pytest.approx(val_info["l1_loss"])  # the prior latent, as at inference
    assert policy.predict_action_chunk(batch).shape == (len(batch["action"]), 1, 8)
    with pytest.raises(ValueError, match="chunk_size = n_action_steps = 1"):
        type(config)(device="cpu", chunk_size=4, n_action_steps=4)
    with pytest.raises(ValueError, match="backbone_norm"):
        type(config)(device="cpu", backbone_norm="batch")


@pytest.mark.parametrize("name, variant", [("diffusion", "diffusion_ddim10"), ("act", "act")])
def test_a_trained_baseline_is_executed_as_a_rendered_strike(
    built_dataset, perception_set, tmp_path, world_config, teleop_config, name, variant
):
    root, _ = built_dataset
    config = TrainConfig(
        policy=name,
        steps=3,
        batch_size=2,
        val_every=3,
        checkpoint_every=3,
        warmup_steps=1,
        threads=1,
        perception_batch=2,
        overrides=SMALL[name],
    )
    metrics = train(root, tmp_path / name, config, progress=False, perception=perception_set)
    assert metrics["perception_scenes"] == 6 and metrics["final_val_loss"] is not None
    controller = PolicyController(tmp_path / name, variant, teleop=teleop_config)
    assert controller.action_space == "strike" and controller.read_out_keys == ("aux.rack_pose",)
    samples = SegmentSamples(root, "train", 1, "keyframe")
    sample = samples.batch([0])
    frame = (sample[IMAGE_KEY][0].permute(1, 2, 0) * 255.0).round().to(torch.uint8).numpy()
    observation = Observation(frame, sample[STATE_KEY][0].numpy(), sample[ENV_KEY][0].numpy())
    with ChimeWorld(world_config, Scene.nominal(7)) as world:
        controller.begin(world, None)
        assert controller.predict(observation).shape == (1, 8)
        assert controller.act(observation).shape == (teleop_config.horizon_steps, 12)
        assert controller.read_outs(observation)["aux.rack_pose"].shape == (4,)


def test_the_diffusion_warm_up_schedule_is_chi_et_al_s():
    s = EMASchedule(power=0.75)
    assert s.at(0) == 0.0 and s.at(20) == pytest.approx(1 - 21**-0.75) and 0.89 < s.at(20) < 0.91
    assert s.at(10**9) == 0.9999 and EMASchedule(decay=0.99).at(5) == 0.99
    assert not EMASchedule().enabled and EMASchedule(decay=0.5).enabled
    with pytest.raises(ValueError, match="ema decay"):
        EMASchedule(decay=1.0)
    from training.policies.contract import PolicyConfigContract

    class OwnSchedule(PolicyConfigContract):  # a config asking for Diffusion Policy's EMA recipe
        ema_power = 0.75

    assert ema_schedule(0.9, OwnSchedule()).power == 0.75
    assert ema_schedule(0.9, PolicyConfigContract()) == EMASchedule(decay=0.9)  # the contract's default: the run's constant decay


def test_the_weight_average_follows_its_schedule():
    p = torch.nn.Parameter(torch.zeros(3))
    average = WeightAverage([p], EMASchedule(decay=0.5))
    with torch.no_grad():
        p.fill_(4.0)
    average.update(1)
    assert torch.equal(average.shadow[0], torch.full((3,), 2.0))
    with torch.no_grad():
        p.fill_(0.0)
    average.update(2)
    average.copy_to_parameters()
    assert torch.equal(p.detach(), torch.full((3,), 1.0))
    with pytest.raises(ValueError, match="ema state has 2 tensors"):
        average.load_state({"p0": torch.zeros(3), "p1": torch.zeros(3)})


def test_a_policy_that_asks_for_ema_is_saved_as_its_average_and_resumes_exactly(built_dataset, tmp_path, monkeypatch):
    root, _ = built_dataset
    config = TrainConfig(
        policy="diffusion", steps=4, batch_size=2, val_every=2, checkpoint_every=2, warmup_steps=1, threads=1, overrides=DP_SMALL
    )
    straight = train(root, tmp_path / "straight", config, progress=False)
    assert straight["ema"] == {"decay": 0.0, "power": 0.75, "inv_gamma": 1.0, "max_decay": 0.9999}
    assert straight["channels_last"]  # Diffusion Policy trains in the channels-last layout; its checkpoints are standard safetensors
    final = load_file(str(tmp_path / "straight" / "model" / "model.safetensors"))
    last = tmp_path / "straight" / "checkpoints" / "step_0000004"
    raw = load_file(str(last / "pretrained_model" / "model.safetensors"))
    shadow = load_file(str(last / "ema.safetensors"))
    policy, _, _, _ = build_policy(config, _meta(root))
    names = [n for n, _ in policy.named_parameters()]
    assert all(torch.equal(final[n], shadow[f"p{i}"]) for i, n in enumerate(names))  # the saved model is the average
    assert any(not torch.equal(final[n], raw[n]) for n in names)  # which differs from the raw weights
    train_killed_after_checkpoint(monkeypatch, 2, root, tmp_path / "resumed", config, progress=False)
    train(root, tmp_path / "resumed", config, progress=False)
    resumed = load_file(str(tmp_path / "resumed" / "model" / "model.safetensors"))
    assert all(torch.equal(final[n], resumed[n]) for n in final)
    assert json.loads((tmp_path / "resumed" / "model" / "copolicy_policy.json").read_text())["policy"] == "diffusion"
