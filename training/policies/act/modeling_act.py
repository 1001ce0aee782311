"""LeRobot's ACTPolicy over the strike, with a trainable backbone normalisation and the read-outs."""

from __future__ import annotations

import torch
from lerobot.policies.act.modeling_act import ACTPolicy
from lerobot.utils.constants import ACTION, OBS_IMAGES
from torch import Tensor, nn
from torch.nn import functional as F  # noqa: N812
from torchvision.ops.misc import FrozenBatchNorm2d

from training.policies.act.configuration_act import CopolicyACTConfig
from training.policies.read_outs import ReadOutMixin, full_precision

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def _group_norms(module: nn.Module) -> None:
    """Replace every FrozenBatchNorm2d under `module` by GroupNorm(channels // 16, channels), in place."""
    for name, child in module.named_children():
        if isinstance(child, FrozenBatchNorm2d):
            channels = child.weight.shape[0]
            setattr(module, name, nn.GroupNorm(channels // 16, channels))
        else:
            _group_norms(child)


class CopolicyACTPolicy(ReadOutMixin, ACTPolicy):
    """`predict_action_chunk(batch)` -> the strike (B, 1, 8) in one call (no temporal ensembling).
    The loss is ACT's: L1 on the strike plus kl_weight x KL of the CVAE posterior in training
    mode; in eval mode (validation) the prior latent is used, as at inference, and the loss is
    the L1 alone. The read-outs see the backbone's layer-4 map average-pooled (B, 512), captured
    by a forward hook, so the image is encoded once a step."""

    config_class = CopolicyACTConfig
    name = "copolicy_act"

    def __init__(self, config: CopolicyACTConfig, **kwargs):
        super().__init__(config, **kwargs)
        if config.backbone_norm == "group":
            _group_norms(self.model.backbone)
        self.image_key = next(iter(config.image_features))
        self.register_buffer("image_mean", torch.tensor(IMAGENET_MEAN)[None, :, None, None], persistent=False)
        self.register_buffer("image_std", torch.tensor(IMAGENET_STD)[None, :, None, None], persistent=False)
        self._init_read_outs(config, self.model.encoder_img_feat_input_proj.in_channels)
        self._captured: list[Tensor] = []
        self.model.backbone.register_forward_hook(lambda module, args, output: self._captured.append(output["feature_map"]))

    def _normalised(self, image: Tensor) -> Tensor:
        return (image - self.image_mean) / self.image_std

    def _inputs(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        batch = dict(batch)
        batch[OBS_IMAGES] = [self._normalised(batch[key]) for key in self.config.image_features]
        if ACTION in batch:
            action = batch[ACTION]
            batch[ACTION] = action[:, None] if action.ndim == 2 else action
            batch["action_is_pad"] = torch.zeros(batch[ACTION].shape[:2], dtype=torch.bool, device=action.device)
        return batch

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """ACT's loss on a normalised batch (L1 on the strike, plus the KL term when its VAE is on) plus the
        read-outs' losses on the pooled backbone feature; (loss, logged terms)."""
        batch = self._inputs(batch)
        self._captured.clear()
        actions_hat, (mu, log_sigma_x2) = self.model(batch)
        h = self._captured.pop().mean(dim=(2, 3))
        l1 = F.l1_loss(actions_hat, batch[ACTION])
        info = {"l1_loss": l1.item()}
        loss = l1
        if mu is not None:
            kld = (-0.5 * (1 + log_sigma_x2 - mu.pow(2) - log_sigma_x2.exp())).sum(-1).mean()
            info["kld_loss"] = kld.item()
            loss = loss + self.config.kl_weight * kld
        with full_precision(h):
            aux_loss, aux_info = self.read_out_loss(h.float(), batch)
        return loss + aux_loss, {**info, **aux_info}

    def image_feature(self, batch: dict[str, Tensor]) -> Tensor:
        """The pooled layer-4 feature (B, 512) of the batch's frame (B, 3, H, W) in [0, 1]."""
        out = self.model.backbone(self._normalised(batch[self.image_key]))["feature_map"].mean(dim=(2, 3))
        self._captured.clear()
        return out

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor]) -> Tensor:
        """The predicted strike (B, 1, 8) for a normalised batch, in eval mode."""
        self.eval()
        actions = self.model(self._inputs({k: v for k, v in batch.items() if k != ACTION}))[0]
        self._captured.clear()
        return actions
