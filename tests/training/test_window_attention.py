"""The GSA encoder's Swin window attention: torchvision's function, the shift mask cached."""

import numpy as np
import pytest
import torch
from torchvision.models.swin_transformer import ShiftedWindowAttention

from infra.onnx_runtime import cpu_session
from training.policies.gsa import GSAConfig, SwinStream
from training.policies.window_attention import MASKED, CachedWindowAttention, shift_mask


def _pair(dim=32, heads=2, shift=2, seed=0):
    torch.manual_seed(seed)
    reference = ShiftedWindowAttention(dim, [4, 4], [shift, shift], heads)
    cached = CachedWindowAttention(dim, [4, 4], [shift, shift], heads)
    cached.load_state_dict(reference.state_dict())  # the same parameters and buffers: checkpoints load unchanged
    return reference, cached


@pytest.mark.parametrize("size, shift", [(16, 2), (16, 0), (8, 2), (4, 2), (6, 2)])
def test_cached_attention_computes_torchvision_s_function(size, shift):
    reference, cached = _pair(shift=shift)
    x = torch.randn(3, size, size, 32)
    for train in (True, False):
        reference.train(train), cached.train(train)
        assert torch.equal(reference(x), cached(x)), (size, shift, train)  # 6 x 6 is not whole windows: torchvision's path


def test_the_mask_is_built_once_per_map_size_and_matches_torchvision_s_regions():
    _, cached = _pair()
    x = torch.randn(1, 8, 8, 32)
    cached(x), cached(x)
    assert list(cached._masks) == [(8, 8, (2, 2), x.device, x.dtype)]
    mask = shift_mask(8, 8, (4, 4), (2, 2))
    assert mask.shape == (4, 16, 16) and set(mask.unique().tolist()) == {MASKED, 0.0}
    assert (mask[0] == 0).all()  # the top-left window holds one region of the shifted map
    assert (mask[3] == MASKED).any() and torch.equal(mask, mask.transpose(1, 2))


def test_bf16_autocast_forward_and_backward_are_torchvision_s():
    reference, cached = _pair()
    a = torch.randn(2, 16, 16, 32, requires_grad=True)
    b = a.detach().clone().requires_grad_(True)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        ya, yb = reference(a), cached(b)
    assert ya.dtype == yb.dtype == torch.bfloat16 and torch.equal(ya, yb)
    ya.float().square().sum().backward()
    yb.float().square().sum().backward()
    assert torch.equal(a.grad, b.grad)
    assert all(torch.equal(p.grad, q.grad) for p, q in zip(reference.parameters(), cached.parameters()))


def test_an_exported_swin_stream_holds_the_mask_as_a_constant(tmp_path):
    onnx = pytest.importorskip("onnx")
    stream = SwinStream(GSAConfig(image_size=64, swin_dim=16)).eval()
    image = torch.rand(2, 3, 64, 64)
    path = tmp_path / "swin.onnx"
    torch.onnx.export(
        stream,
        (image[:1],),
        str(path),
        input_names=["image"],
        output_names=["tokens"],
        dynamic_axes={"image": {0: "batch"}, "tokens": {0: "batch"}},
        opset_version=17,
        dynamo=False,
    )
    ops = {node.op_type for node in onnx.load(str(path)).graph.node}
    assert "ScatterND" not in ops and "Range" not in ops  # no mask built per call, no padding arithmetic
    with torch.no_grad():
        expected = stream(image).numpy()
    assert np.abs(cpu_session(path).run(None, {"image": image.numpy()})[0] - expected).max() < 1e-5  # batch 2 through the dynamic axis
