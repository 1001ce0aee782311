"""GMP policy: h = GSA(O); z = fuse(h, cond(N^r, c, state)); p(tau | z) = mixture of K Gaussians."""

from __future__ import annotations

from lerobot.policies.pretrained import PreTrainedPolicy

from training.policies.gmp.configuration_gmp import GMPConfig
from training.policies.gsa import GSAEncoder
from training.policies.mdn import MixtureDensityHead, MSEHead
from training.policies.segment import SegmentPolicyMixin


class GMPPolicy(SegmentPolicyMixin, PreTrainedPolicy):
    config_class = GMPConfig
    name = "gmp"

    def __init__(self, config: GMPConfig, **kwargs):
        PreTrainedPolicy.__init__(self, config)
        self.config = config
        self.encoder = GSAEncoder(config.gsa_config())
        self._init_segment(config, self.encoder.out_dim)
        out_dim = config.horizon * self.action_dim
        if config.head == "mdn":
            self.head = MixtureDensityHead(config.fusion_dim, out_dim, config.num_components, config.min_scale, config.lowrank_rank)
        else:
            self.head = MSEHead(config.fusion_dim, out_dim)

    def distribution(self, batch):
        """The predicted mixture as a torch.distributions object (mdn head only), for analysis and sampling."""
        if not isinstance(self.head, MixtureDensityHead):
            raise TypeError("distribution() needs the mdn head")
        return self.head.distribution(self._latent(batch))
