import pytest
import torch

from tests.helpers import fit
from training.policies.bc import BCConfig, BCPolicy
from training.trainer import TrainConfig, build_policy


@pytest.mark.parametrize("name", ["bc_resnet", "bc_tokens"])
def test_bc_baselines_train_predict_and_round_trip(chunk_batch, tmp_path, name):
    meta, batch = chunk_batch
    policy, pre, post, config = build_policy(
        TrainConfig(policy=name, overrides={"action_space": "joints", "horizon": 16, "n_action_steps": 8}), meta
    )
    normalised = pre(dict(batch))
    loss, info = policy.forward(normalised)
    assert torch.isfinite(loss) and "mse" in info
    loss.backward()
    policy.eval()
    chunk = policy.predict_action_chunk(normalised)
    assert chunk.shape == (4, 16, 12) and post(chunk[:, 0]).shape == (4, 12)
    policy.save_pretrained(tmp_path / name)
    loaded = BCPolicy.from_pretrained(tmp_path / name)
    loaded.eval()
    assert loaded.config.encoder == config.encoder
    torch.testing.assert_close(loaded.predict_action_chunk(normalised), chunk)


@pytest.mark.parametrize("name", ["bc_resnet", "bc_tokens"])
def test_bc_baselines_fit_a_batch(chunk_batch, name):
    meta, batch = chunk_batch
    policy, pre, _, _ = build_policy(
        TrainConfig(policy=name, overrides={"action_space": "joints", "horizon": 16, "n_action_steps": 8, "image_size": 64}), meta
    )
    normalised = pre(dict(batch))
    losses = fit(policy, normalised, 120)
    assert losses[-1] < 0.2 * losses[0], (losses[0], losses[-1])  # overfits four real samples


@pytest.mark.parametrize(
    "bad, message", [({"encoder": "vit"}, "bc.encoder"), ({"image_size": 100}, "multiple of patch_size"), ({"mode": "x"}, "bc.mode")]
)
def test_bad_bc_configs_are_rejected(bad, message):
    with pytest.raises(ValueError, match=message):
        BCConfig(device="cpu", **bad)
