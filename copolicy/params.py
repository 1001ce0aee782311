"""`params.yaml`: one file, profiles that select sizes only.

Top-level keys: `profile` (the active one), `profiles` (name -> overrides, deep-merged over the
base sections), and the base sections `world`, `teleop`, `collect`, `build`, `perception`, `anchors`, `train`,
`train_matrix`, `evaluate`, `scenario_suites`, `evaluation_rows`, `cocreate`, `ladder`, `perception_probe`, `data_scaling`. Pick a profile by editing
`profile:`, with `dvc exp run -S profile=smoke`, or per command with `--profile`.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cocreation.anchors.config import AnchorConfig
from cocreation.config import CocreateConfig
from evaluation.config import EvaluateConfig, LadderConfig, ProbeConfig
from infra.config_loading import ConfigError, build_config, read_yaml
from pipeline.dataset.config import BuildConfig, PerceptionConfig
from pipeline.sim.config import WorldConfig
from pipeline.teleop.config import TeleopConfig
from training.config import TrainConfig

PROFILES = ("smoke", "default", "paper")


@dataclass(frozen=True)
class CollectParams:
    """params `collect`: episodes in all, the collection seed, processes per shard and the DVC shards."""

    episodes: int = 240
    seed: int = 0
    workers: int = 1  # processes per collect invocation
    shards: tuple[int, ...] = (0, 1)  # DVC foreach items; episodes are split into len(shards) blocks

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if sorted(self.shards) != list(range(len(self.shards))):
            raise ValueError(f"shards must be 0..K-1, got {list(self.shards)}")


@dataclass(frozen=True)
class TrainGroup:
    """A policy x seed block of training runs (`runs/train/<policy>/<seed>`)."""

    policies: tuple[str, ...] = ()
    seeds: tuple[int, ...] = (0,)

    def __post_init__(self) -> None:
        if not self.seeds:
            raise ValueError("seeds: expected at least one seed")
        for name, values in (("policies", self.policies), ("seeds", self.seeds)):
            if len(set(values)) != len(values):
                raise ValueError(f"{name}: duplicates in {list(values)}")


@dataclass(frozen=True)
class TrainMatrix:
    """Which policies train with which seeds: DVC stages `train@<policy>-<seed>` (`replicated`, the
    headline comparison, every seed) and `train_single@<policy>-<seed>` (`single`: ablations,
    further baselines and the ladder's reference). Fixed lists: DVC reads them before profiles apply."""

    replicated: TrainGroup = field(default_factory=lambda: TrainGroup(("gmp",), (0, 1, 2)))
    single: TrainGroup = field(default_factory=TrainGroup)

    def __post_init__(self) -> None:
        both = sorted(set(self.replicated.policies) & set(self.single.policies))
        if both:
            raise ValueError(f"policies {both} are in both replicated and single (each policy trains in one group)")

    def seeds_of(self, policy: str) -> tuple[int, ...]:
        """The seeds `policy` is trained with; ValueError naming the matrix when it is not trained."""
        for group in (self.replicated, self.single):
            if policy in group.policies:
                return group.seeds
        raise ValueError(
            f"train_matrix: policy {policy!r} is not trained (replicated {list(self.replicated.policies)}, "
            f"single {list(self.single.policies)})"
        )


@dataclass(frozen=True)
class EvaluationRow:
    """One row of the striking tables (DVC stage evaluate@<row>): a registry policy evaluated on
    `suites` for every seed its checkpoints were trained with (`train_matrix`), from `<checkpoints>/<seed>`."""

    policy: str
    checkpoints: str  # e.g. runs/train/gmp
    suites: tuple[str, ...] = ("default",)


@dataclass(frozen=True)
class DataScaling:
    """The data-scaling curve (DVC stages `train_scaling@<policy>-<percent>` ->
    `runs/scaling/<policy>-<percent>`, `evaluate_scaling@<policy>-<percent>` ->
    `runs/eval_scaling/<policy>-<percent>`): each policy retrained with `seed` on the first
    `train_percent` % of the train split's demonstrations and evaluated on `suite`; its 100 % point
    is the `train_matrix` run of that seed (evaluation row `<policy>`). Fixed lists: DVC reads them
    before profiles apply."""

    policies: tuple[str, ...] = ()
    train_percent: tuple[int, ...] = (25, 50)
    seed: int = 0
    suite: str = "default"

    def __post_init__(self) -> None:
        if len(set(self.policies)) != len(self.policies):
            raise ValueError(f"policies: duplicates in {list(self.policies)}")
        if (
            not self.train_percent
            or any(not 1 <= p <= 99 for p in self.train_percent)
            or len(set(self.train_percent)) != len(self.train_percent)
        ):
            raise ValueError(
                f"train_percent: expected distinct shares in [1, 99] (100 % is the train_matrix run), got {list(self.train_percent)}"
            )


@dataclass(frozen=True)
class ProjectParams:
    """Every section of params.yaml as a typed config, after the active profile is applied."""

    profile: str = "default"
    world: WorldConfig = field(default_factory=WorldConfig)
    teleop: TeleopConfig = field(default_factory=TeleopConfig)
    collect: CollectParams = field(default_factory=CollectParams)
    build: BuildConfig = field(default_factory=BuildConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    anchors: AnchorConfig = field(default_factory=AnchorConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    train_matrix: TrainMatrix = field(default_factory=TrainMatrix)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)
    scenario_suites: tuple[str, ...] = ("default", "ablation", "generalisation")
    evaluation_rows: dict[str, EvaluationRow] = field(default_factory=dict)
    cocreate: CocreateConfig = field(default_factory=CocreateConfig)
    ladder: LadderConfig = field(default_factory=LadderConfig)
    perception_probe: ProbeConfig = field(default_factory=ProbeConfig)
    data_scaling: DataScaling = field(default_factory=DataScaling)

    def __post_init__(self) -> None:
        scaling = self.data_scaling
        if scaling.policies and scaling.suite not in self.scenario_suites:
            raise ValueError(f"data_scaling.suite {scaling.suite!r} is not in scenario_suites {list(self.scenario_suites)}")
        for policy in scaling.policies:
            if scaling.seed not in self.train_matrix.seeds_of(policy):
                raise ValueError(
                    f"data_scaling: policy {policy!r} is not trained with seed {scaling.seed} in train_matrix (its 100 % point)"
                )
            row = self.evaluation_rows.get(policy)
            if row is None or row.policy != policy or scaling.suite not in row.suites:
                raise ValueError(
                    f"data_scaling: expected an evaluation row {policy!r} (policy {policy!r}) on suite {scaling.suite!r} for the 100 % point"
                )


def _deep_merge(base: dict, override: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def resolve_params(raw: dict[str, Any], profile: str | None = None, source: str = "params") -> ProjectParams:
    """Apply the chosen profile's overrides and build typed params; errors name `source` and the field."""
    raw = dict(raw)
    chosen = profile or raw.pop("profile", "default")
    raw.pop("profile", None)
    profiles = raw.pop("profiles", {}) or {}
    if chosen not in profiles and chosen not in PROFILES:
        raise ConfigError(f"{source}: profile {chosen!r} is not defined; expected one of {sorted(set(profiles) | set(PROFILES))}")
    merged = _deep_merge(raw, profiles.get(chosen, {}) or {})
    try:
        return build_config(ProjectParams, {"profile": chosen, **merged})
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def load_params(path: Path | str | None, profile: str | None = None) -> ProjectParams:
    """Load `path` (or the built-in defaults when None) with `profile` applied."""
    if path is None:
        return resolve_params({}, profile, "defaults")
    return resolve_params(read_yaml(Path(path)), profile, str(path))


DEFAULT_PARAMS = Path("params.yaml")


def params_from_args(args: Any) -> ProjectParams:
    """Params for a CLI command: `--params` (default ./params.yaml when present, else the
    built-in defaults) with `--profile` applied."""
    path, profile = getattr(args, "params", None), getattr(args, "profile", None)
    if path is None and DEFAULT_PARAMS.exists():
        path = DEFAULT_PARAMS
    if path is None and profile is not None:
        raise ConfigError(f"--profile {profile}: no params file to take it from (no ./params.yaml); pass --params FILE")
    return load_params(path, profile)
