"""GMP policy: h = GSA(O); z = fuse(h, cond(N^r, c, state)); p(tau | z) = mixture of K Gaussians."""

from __future__ import annotations

from lerobot.policies.pretrained import PreTrainedPolicy
from torch import Tensor, nn

from training.data import AUX_POSE_KEY
from training.policies.gmp.configuration_gmp import GMPConfig
from training.policies.gsa import GSAEncoder
from training.policies.mdn import MixtureDensityHead, MSEHead
from training.policies.read_outs import AUX_POSE_DIM
from training.policies.segment import SegmentPolicyMixin


class PoseEncoder(nn.Module):
    """Privileged perception (the ladder's upper bound, not a policy): the recorded rack pose
    `aux.rack_pose` (B, 4) -> h (B, out_dim) by an MLP, in place of the GSA encoder."""

    def __init__(self, out_dim: int):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(AUX_POSE_DIM, out_dim), nn.GELU(), nn.Linear(out_dim, out_dim), nn.GELU())
        self.out_dim = out_dim

    def forward(self, pose: Tensor) -> Tensor:
        """h (B, out_dim) of the recorded rack pose (B, 4)."""
        return self.net(pose)


class GMPPolicy(SegmentPolicyMixin, PreTrainedPolicy):
    """GMP: the GSA encoder of one frame, fused with the note plan, c and the joint state, and the K-component
    mixture-density head over the segment (or the strike)."""

    config_class = GMPConfig
    name = "gmp"

    def __init__(self, config: GMPConfig, **kwargs):
        PreTrainedPolicy.__init__(self, config)
        self.config = config
        self.encoder = PoseEncoder(config.model_dim) if config.privileged_pose else GSAEncoder(config.gsa_config())
        self._init_segment(config, self.encoder.out_dim)
        out_dim = config.horizon * self.action_dim
        if config.head == "mdn":
            self.head = MixtureDensityHead(
                config.fusion_dim,
                out_dim,
                config.num_components,
                config.min_scale,
                config.lowrank_rank,
                config.mean_weight,
                config.inference,
            )
        else:
            self.head = MSEHead(config.fusion_dim, out_dim)

    def image_feature(self, batch: dict[str, Tensor]) -> Tensor:
        """h (B, encoder out_dim): the GSA encoding of the batch's frame, or for the privileged
        reference the encoding of the recorded rack pose."""
        if self.config.privileged_pose:
            if AUX_POSE_KEY not in batch:
                raise KeyError(f"gmp with privileged_pose needs {AUX_POSE_KEY!r} (the scene's rack pose) in the batch")
            return self.encoder(batch[AUX_POSE_KEY])
        return super().image_feature(batch)

    def distribution(self, batch):
        """The predicted mixture as a torch.distributions object (mdn head only), for analysis and sampling."""
        if not isinstance(self.head, MixtureDensityHead):
            raise TypeError("distribution() needs the mdn head")
        return self.head.distribution(self._latent(batch))
