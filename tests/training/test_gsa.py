"""The GSA encoder's guided attention computes softmax(Q K^T / sqrt(d_k) + B) V, in fp32 and under bf16 autocast."""

import pytest
import torch

from training.policies.gsa import GuidedAttention


def _textbook(attention: GuidedAttention, q, k, v):
    """The paper's formula, term by term, on (B, N, d) queries, keys and values."""
    b, n, d = q.shape
    split = lambda t: t.view(b, n, attention.heads, attention.d_k).transpose(1, 2)  # noqa: E731
    scores = split(q) @ split(k).transpose(-1, -2) / attention.d_k**0.5 + attention.bias[:, attention.index]
    return attention.out((torch.softmax(scores, -1) @ split(v)).transpose(1, 2).reshape(b, n, d))


@pytest.mark.parametrize("dim, heads", [(64, 4), (48, 4)])  # d_k 16 (scale a power of two) and 12
def test_guided_attention_is_the_formula_with_its_gradients(dim, heads):
    torch.manual_seed(0)
    attention = GuidedAttention(dim, heads, grid=4)
    with torch.no_grad():
        attention.bias.normal_()  # a bias that matters (it starts at zero)
    q, k, v = (torch.randn(3, 16, dim, requires_grad=True) for _ in range(3))
    weight = torch.randn(3, 16, dim)
    grads = []
    for function in (attention, lambda *t: _textbook(attention, *t)):
        attention.zero_grad(), [t.grad is None or t.grad.zero_() for t in (q, k, v)]
        out = function(q, k, v)
        (out * weight).sum().backward()
        grads.append((out.detach(), *(t.grad.clone() for t in (q, k, v)), attention.bias.grad.clone()))
    for fast, reference in zip(*grads):
        assert torch.allclose(fast, reference, rtol=1e-5, atol=1e-6)


def test_under_bf16_autocast_the_biased_scores_stay_fp32():
    """bf16 scores + the fp32 bias promote to fp32 before the softmax (no in-place add into bf16)."""
    torch.manual_seed(0)
    attention = GuidedAttention(64, 4, grid=4)
    with torch.no_grad():
        attention.bias.normal_()
    q, k, v = (torch.randn(2, 16, 64) for _ in range(3))
    with torch.autocast("cpu", dtype=torch.bfloat16):
        fast, reference = attention(q, k, v), _textbook(attention, q, k, v)
    assert fast.dtype == reference.dtype == torch.bfloat16 and torch.equal(fast, reference)
