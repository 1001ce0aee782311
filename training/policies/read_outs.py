"""Training-only perception read-outs, the same for every image policy.

A read-out is a linear map from a policy's image feature h (B, D) to a recorded scene quantity:
`aux.rack_pose` (B, 4: rack offset x, y, z / 2.5 cm, yaw / 8 deg) when the config's
`aux_pose_weight` > 0, `aux.camera_pose` (B, 6: the camera's jitter) when `aux_camera_weight` > 0.
Their weighted MSE is added to the policy's loss on demonstration batches and is the whole loss on
perception-set batches (scenes without demonstrations). They supervise the image encoder only;
no policy acts on them, and at inference the policy sees its inputs alone. A policy using the
mixin provides `image_key` and `image_feature(batch) -> h` (B, D).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from training.data import AUX_CAMERA_KEY, AUX_POSE_KEY, AUX_SCALES

AUX_POSE_DIM = len(AUX_SCALES[AUX_POSE_KEY])  # 4: training-only target `aux.rack_pose` (training.data.rack_pose_target)
AUX_CAMERA_DIM = len(AUX_SCALES[AUX_CAMERA_KEY])  # 6: training-only target `aux.camera_pose` (training.data.camera_pose_target)
READ_OUTS = (
    ("aux_pose", AUX_POSE_KEY, "aux_pose_weight", AUX_POSE_DIM),
    ("aux_camera", AUX_CAMERA_KEY, "aux_camera_weight", AUX_CAMERA_DIM),
)


def full_precision(x: Tensor):
    """A region without autocast on x's device: the heads and losses run in fp32 whatever the
    encoder ran in (`train.precision`)."""
    return torch.autocast(x.device.type, enabled=False)


class ReadOutMixin:
    """The training-only read-outs of a policy's image feature (module docstring); the policy supplies
    `image_key` and `image_feature`."""

    def _init_read_outs(self, config, feature_dim: int) -> None:
        """One linear read-out (feature_dim -> target dim) per auxiliary weight > 0 in `config`."""
        for name, _, weight, dim in READ_OUTS:
            setattr(self, name, nn.Linear(feature_dim, dim) if getattr(config, weight) > 0 else None)

    def aux_heads(self) -> list[tuple[str, nn.Module, str, float]]:
        """(name, read-out, batch key, weight) of the auxiliary perception losses this policy has."""
        return [
            (name, getattr(self, name), key, getattr(self.config, weight))
            for name, key, weight, _ in READ_OUTS
            if getattr(self, name, None) is not None
        ]

    def read_out_loss(self, h: Tensor, batch: dict[str, Tensor], prefix: str = "") -> tuple[Tensor, dict]:
        """sum of weight x MSE(read-out(h), target) over the read-outs whose target `batch` carries
        (zero when it carries none, e.g. validation batches), and each MSE as `<prefix><name>_mse`."""
        loss, info = h.new_zeros(()), {}
        for name, module, key, weight in self.aux_heads():
            if key in batch:
                term = ((module(h) - batch[key]) ** 2).mean()
                loss = loss + weight * term
                info[f"{prefix}{name}_mse"] = term.item()
        return loss, info

    def perception_loss(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Weighted read-out MSEs on a perception batch (frames `image_key` (B, 3, H, W) in [0, 1] with
        `aux.*` targets, no action): extra supervision of the image encoder from scenes without demonstrations."""
        if not any(key in batch for _, _, key, _ in self.aux_heads()):
            raise ValueError(
                f"{self.name}: a perception batch needs an auxiliary read-out (aux_pose_weight or aux_camera_weight > 0) "
                "and its target in the batch"
            )
        h = self.image_feature(batch)
        with full_precision(h):
            return self.read_out_loss(h.float(), batch, "perception_")
