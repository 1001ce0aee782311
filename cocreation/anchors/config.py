"""Anchor-bank settings (`params.yaml` section `anchors`): a plain dataclass, no corpus or embedding code."""

from __future__ import annotations

from dataclasses import dataclass

from cocreation.anchors.styles import STYLES


@dataclass(frozen=True)
class AnchorConfig:
    """The semantic anchor bank of `copolicy anchors build` and its retrieval weights (latency in ms, tempo in BPM)."""

    count: int = 240
    seed: int = 0
    max_tunes_read: int = 3000  # bound on corpus tunes parsed
    handmade_share_max: float = 0.25  # at most this share of anchors may be hand-made motifs
    max_latency_ms: float = 500.0
    tempo_limit_bpm: float = 133.0  # single-arm repetition limit of the operator (see constraints)
    tempo_weight: float = 0.15  # retrieval: weight of the explicit tempo match
    meter_weight: float = 0.1  # retrieval: weight of the explicit metre match

    def __post_init__(self) -> None:
        if self.count < len(STYLES):
            raise ValueError(f"count must be at least the number of styles ({len(STYLES)}), got {self.count}")
