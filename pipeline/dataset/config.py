"""Dataset build and perception-set settings (`params.yaml` sections `build`, `perception`): plain dataclasses."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class BuildConfig:
    """The LeRobot v3 dataset `copolicy build` writes: repo id, scene-level split fractions (sum 1), the video codec."""

    repo_id: str = "copolicy/chime"
    split_fractions: dict[str, float] = field(default_factory=lambda: {"train": 0.8, "val": 0.1, "test": 0.1})
    split_seed: int = 0
    vcodec: str = "libsvtav1"  # AV1: ~2.5 ms per decoded sample; h264 is ~15x slower to decode
    robot_type: str = "copolicy_bimanual_chime"
    license: str = "apache-2.0"


@dataclass(frozen=True)
class PerceptionConfig:
    """The perception set of `copolicy perception`: `scenes` pre-action frames of scenes without demonstrations."""

    scenes: int = 0  # 0 = no perception set (the stage writes an empty one)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.scenes < 0:
            raise ValueError(f"perception.scenes must be >= 0, got {self.scenes}")
