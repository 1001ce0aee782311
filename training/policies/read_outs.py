"""Training-only perception read-outs, the same for every image policy.

A read-out maps a policy's image feature h (B, D) to a recorded scene quantity:
`aux.rack_pose` (B, 4: rack offset x, y, z / 2.5 cm, yaw / 8 deg) when the config's
`aux_pose_weight` > 0, `aux.camera_pose` (B, 6: the camera's jitter) when `aux_camera_weight` > 0,
linearly; and `aux.target_tube` (B, 2: where the tube of the planned note hangs, x, y / 0.1 m)
when `aux_target_weight` > 0, by one linear map per tube slot, the planned slot's (read off the
note plan's one-hot, `observation.environment_state[:8]`, which every policy is given), so that
the image feature must say where each tube is, not only where the rack is (issue #36). Their
weighted MSE is added to the policy's loss on demonstration batches; the first two are the whole
loss on perception-set batches (scenes without demonstrations, so without a planned note). They
supervise the image encoder only; no policy acts on them, and at inference the policy sees its
inputs alone. A policy using the mixin provides `image_key` and `image_feature(batch) -> h` (B, D).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from pipeline.dataset.layout import ENV_KEY
from pipeline.sim.config import MAX_TUBES
from training.data import AUX_CAMERA_KEY, AUX_POSE_KEY, AUX_SCALES, AUX_TARGET_KEY


@dataclass(frozen=True)
class ReadOut:
    """One read-out: its module's attribute name, the batch key of its target, the config field of
    its weight, the target's size, and whether it is read for the planned tube slot."""

    name: str
    key: str
    weight: str
    dim: int
    per_planned_tube: bool = False


READ_OUTS = (
    ReadOut("aux_pose", AUX_POSE_KEY, "aux_pose_weight", len(AUX_SCALES[AUX_POSE_KEY])),  # training.data.rack_pose_target
    ReadOut("aux_camera", AUX_CAMERA_KEY, "aux_camera_weight", len(AUX_SCALES[AUX_CAMERA_KEY])),  # training.data.camera_pose_target
    ReadOut("aux_target", AUX_TARGET_KEY, "aux_target_weight", len(AUX_SCALES[AUX_TARGET_KEY]), per_planned_tube=True),
)
AUX_POSE_DIM = READ_OUTS[0].dim  # 4: the rack pose (the ladder's privileged reference reads it as its input)


class PlannedTubeReadOut(nn.Module):
    """One linear map (D -> dim) per tube slot; `forward(h (B, D), slot (B,) long) -> (B, dim)` applies
    each row's slot's map."""

    def __init__(self, feature_dim: int, dim: int, slots: int = MAX_TUBES):
        super().__init__()
        per_slot = nn.Linear(feature_dim, dim * slots)  # initialised as nn.Linear initialises one map
        self.weight = nn.Parameter(per_slot.weight.detach().view(slots, dim, feature_dim).clone())
        self.bias = nn.Parameter(per_slot.bias.detach().view(slots, dim).clone())

    def forward(self, h: Tensor, slot: Tensor) -> Tensor:
        """(B, dim): row b is weight[slot[b]] @ h[b] + bias[slot[b]]."""
        return torch.einsum("bd,bod->bo", h, self.weight[slot]) + self.bias[slot]


def planned_slot(batch: dict[str, Tensor]) -> Tensor:
    """(B,) long: the planned tube's slot, the largest of the note plan's eight one-hot entries (they
    stay largest under the preprocessor's per-entry standardisation: a 1 maps above every 0)."""
    env = batch[ENV_KEY]
    env = env[:, -1] if env.ndim == 3 else env  # (B, T, E) with an observation time axis: the current frame's
    return env[:, :MAX_TUBES].argmax(dim=-1)


def apply_read_out(module: nn.Module, h: Tensor, batch: dict[str, Tensor]) -> Tensor:
    """A read-out's guess (B, dim) from the image feature h (B, D); a per-tube read-out reads the
    planned slot off `batch`'s note plan."""
    return module(h, planned_slot(batch)) if isinstance(module, PlannedTubeReadOut) else module(h)


def full_precision(x: Tensor):
    """A region without autocast on x's device: the heads and losses run in fp32 whatever the
    encoder ran in (`train.precision`)."""
    return torch.autocast(x.device.type, enabled=False)


class ReadOutMixin:
    """The training-only read-outs of a policy's image feature (module docstring); the policy supplies
    `image_key` and `image_feature`."""

    def _init_read_outs(self, config, feature_dim: int) -> None:
        """One read-out (feature_dim -> target dim; per tube slot where the read-out says so) per
        auxiliary weight > 0 in `config`."""
        for r in READ_OUTS:
            if getattr(config, r.weight) <= 0:
                setattr(self, r.name, None)
            else:
                setattr(self, r.name, PlannedTubeReadOut(feature_dim, r.dim) if r.per_planned_tube else nn.Linear(feature_dim, r.dim))

    def aux_heads(self) -> list[tuple[str, nn.Module, str, float]]:
        """(name, read-out, batch key, weight) of the auxiliary perception losses this policy has."""
        return [
            (r.name, getattr(self, r.name), r.key, getattr(self.config, r.weight))
            for r in READ_OUTS
            if getattr(self, r.name, None) is not None
        ]

    def read_out_loss(self, h: Tensor, batch: dict[str, Tensor], prefix: str = "") -> tuple[Tensor, dict]:
        """sum of weight x MSE(read-out(h), target) over the read-outs whose target `batch` carries
        (zero when it carries none, e.g. validation batches), and each MSE as `<prefix><name>_mse`."""
        loss, info = h.new_zeros(()), {}
        for name, module, key, weight in self.aux_heads():
            if key in batch:
                term = ((apply_read_out(module, h, batch) - batch[key]) ** 2).mean()
                loss = loss + weight * term
                info[f"{prefix}{name}_mse"] = term.item()
        return loss, info

    def perception_loss(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Weighted read-out MSEs on a perception batch (frames `image_key` (B, 3, H, W) in [0, 1] with
        `aux.*` targets, no action): extra supervision of the image encoder from scenes without demonstrations."""
        if not any(key in batch for _, _, key, _ in self.aux_heads()):
            raise ValueError(
                f"{self.name}: a perception batch needs an auxiliary read-out of the scene (aux_pose_weight or aux_camera_weight > 0) "
                "and its target in the batch"
            )
        h = self.image_feature(batch)
        with full_precision(h):
            return self.read_out_loss(h.float(), batch, "perception_")
