import pytest
import torch
from torch.distributions import Categorical, Independent, MixtureSameFamily, Normal

from training.policies.mdn import MixtureDensityHead, MSEHead


def test_log_likelihood_equals_mixture_same_family():
    torch.manual_seed(0)
    head = MixtureDensityHead(16, 24, num_components=6)
    z, target = torch.randn(5, 16), torch.randn(5, 24)
    logits, means, scales, _ = head.parameters_of(z)
    reference = MixtureSameFamily(Categorical(logits=logits), Independent(Normal(means, scales), 1)).log_prob(target)
    torch.testing.assert_close(head.distribution(z).log_prob(target), reference)
    torch.testing.assert_close(MixtureDensityHead.diagonal_log_prob(logits, means, scales, target), reference, rtol=1e-5, atol=1e-4)


def test_lowrank_distribution_is_a_proper_density():
    torch.manual_seed(0)
    head = MixtureDensityHead(8, 10, num_components=3, lowrank_rank=2)
    dist = head.distribution(torch.randn(4, 8))
    assert dist.log_prob(torch.randn(4, 10)).shape == (4,) and dist.sample().shape == (4, 10)


def _fit(head, steps=600):
    torch.manual_seed(1)
    z = torch.ones(256, 4)
    modes = torch.tensor([[1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])  # same input, two distinct segments
    target = modes[torch.arange(256) % 2] + 0.05 * torch.randn(256, 3)
    optimizer = torch.optim.Adam(head.parameters(), lr=3e-2)
    for _ in range(steps):
        optimizer.zero_grad()
        loss, _ = head.loss(z, target)
        loss.backward()
        optimizer.step()
    return modes, head


def test_mixture_head_keeps_both_modes_while_mse_lands_between():
    modes, mdn = _fit(MixtureDensityHead(4, 3, num_components=6))
    z = torch.ones(1, 4)
    out = mdn.predict(z, "mode")[0]
    assert min((out - m).abs().max() for m in modes) < 0.15, out  # lands on one mode
    with torch.no_grad():
        logits, means, _, _ = mdn.parameters_of(z)
    weights = torch.softmax(logits, -1)[0]
    mass = [float(weights[((means[0] - m).abs().max(-1).values < 0.2)].sum()) for m in modes]
    assert min(mass) > 0.3, mass  # mass on both modes, no collapse
    _, mse = _fit(MSEHead(4, 3))
    between = mse.predict(z)[0]
    assert between.abs().max() < 0.15, between  # the average of the two modes


def test_inference_modes_and_bad_values():
    head = MixtureDensityHead(4, 6, num_components=2)
    z = torch.randn(3, 4)
    assert head.predict(z, "mode").shape == (3, 6) and head.predict(z, "mean").shape == (3, 6)
    with pytest.raises(ValueError, match="inference"):
        head.predict(z, "median")
