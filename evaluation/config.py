"""Typed configs of the striking evaluation (params.yaml `evaluate`); imports nothing heavy."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class RolloutConfig:
    """How one trial runs and is judged: ticks held after the segment, the closest-approach threshold (m) between
    E_vis and E_sem, and when listening starts (s)."""

    tail_ticks: int = 8  # ticks after the segment holding its last command (late contacts, ring-out)
    approach_m: float = 0.06  # E_vis vs E_sem threshold of the closest approach to the rack
    listen_after_s: float = 0.1  # F_s is the first note heard after this (earlier onsets are residual ringing)

    def __post_init__(self) -> None:
        if self.tail_ticks < 0:
            raise ValueError(f"evaluate.tail_ticks must be >= 0, got {self.tail_ticks}")


@dataclass(frozen=True)
class EvaluateConfig:
    """params `evaluate`: worker processes and torch threads, the latency pass (calls, warm-up), bootstrap
    resamples, audio kept, Ray, and the rollout."""

    workers: int = 2
    threads: int = 1  # torch and BLAS threads per worker, torch threads for the latency pass
    latency_calls: int = 50
    latency_warmup: int = 5
    max_trials_per_group: int | None = None  # smoke runs
    bootstrap: int = 2000
    save_audio: bool = True
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    ray_address: str | None = None  # e.g. "auto" or "ray://head:10001": trials run as Ray tasks on that cluster (evaluation.ray_trials)
    ray_chunk: int = 10  # trials per Ray task

    def __post_init__(self) -> None:
        if self.ray_chunk < 1:
            raise ValueError(f"evaluate.ray_chunk must be >= 1, got {self.ray_chunk}")
        for name in ("workers", "threads", "latency_calls"):
            if getattr(self, name) < 1:
                raise ValueError(f"evaluate.{name} must be >= 1, got {getattr(self, name)}")


@dataclass(frozen=True)
class LadderConfig:
    """params.yaml `ladder` (copolicy diagnose ladder): rungs and the consistency measurement."""

    suite: str = "validation"  # never an evaluation suite: the ladder is used to choose
    trials: int | None = None  # first N trials of the suite (None = all)
    rack_errors_m: tuple[float, ...] = (0.003, 0.006, 0.01, 0.02)
    joint_offsets_rad: tuple[float, ...] = (0.005, 0.01, 0.02)
    blind: bool = True
    camera_blind: bool = True  # the rung that ignores the camera's jitter (perturbed_expert.rack_seen_from_nominal_camera)
    consistency_scenes: int = 30  # near-identical scene pairs, one (tube, arm, mode) each
    near_shift_m: float = 0.001
    seed: int = 0
    policies: dict[str, str] = field(default_factory=dict)  # rung name -> checkpoint dir[:registry variant]

    def __post_init__(self) -> None:
        if self.consistency_scenes < 1 or self.near_shift_m < 0:
            raise ValueError(
                f"ladder.consistency_scenes must be >= 1 and near_shift_m >= 0, got {self.consistency_scenes}, {self.near_shift_m}"
            )


@dataclass(frozen=True)
class ProbeConfig:
    """params.yaml `perception_probe` (copolicy diagnose perception, `evaluation.perception_probe`)."""

    fit_scenes: int = 400  # probe-fit frames, training layout family
    seed: int = 0
    ridge_alphas: tuple[float, ...] = (0.01, 0.1, 1.0, 10.0, 100.0)  # penalties tried, on standardised features
    folds: int = 5
    checkpoints: dict[str, str] = field(default_factory=dict)  # DVC stage diagnose_perception@<name>: name -> checkpoint dir

    def __post_init__(self) -> None:
        if self.fit_scenes < 2 * self.folds or self.folds < 2:
            raise ValueError(f"perception_probe: need folds >= 2 and fit_scenes >= 2 x folds, got {self.fit_scenes}, {self.folds}")
        if not self.ridge_alphas or min(self.ridge_alphas) <= 0:
            raise ValueError(f"perception_probe.ridge_alphas: expected positive penalties, got {list(self.ridge_alphas)}")
