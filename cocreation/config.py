"""Typed configs of the co-creation study (params.yaml `cocreate`); imports nothing heavy."""

from __future__ import annotations

from dataclasses import dataclass

# Reference performances of known quality (cocreation.controls), best to worst as a listener must rank them.
CONTROLS = ("planned_clean", "off_beat", "wrong_key", "flail", "monotone", "echo", "silence")


@dataclass(frozen=True)
class CocreateConfig:
    """params.yaml `cocreate`: the planner x policy grid, the checkpoints and the rating panel."""

    sessions: str = "default"  # built-in name (cocreation/session_sets/<name>.yaml) or a file
    policies: tuple[str, ...] = ("gmp", "diffusion", "bc_resnet", "bc_tokens", "gp2e", "expert")
    planners: tuple[str, ...] = ("anchored", "unanchored")
    checkpoints_dir: str = "runs/train"  # <dir>/<trained policy>/<checkpoint_seed>
    checkpoint_seed: int = 0
    raters: int = 10
    human_raters: tuple[str, ...] = ()  # rater ids given blinded assignments for `copolicy ratings import`
    panel_seed: int = 0
    workers: int = 2
    max_sessions_per_kind: int | None = None  # smoke runs
    bootstrap: int = 2000
    controls: tuple[str, ...] = CONTROLS  # validity controls rendered for every planned session (cocreation.controls)
    validity_sessions: tuple[
        str, ...
    ] = ()  # more session sets whose sessions get the controls only (a calibration study); the checks pool them

    def __post_init__(self) -> None:
        if self.raters < 1 or self.workers < 1:
            raise ValueError(f"cocreate.raters and cocreate.workers must be >= 1, got {self.raters}, {self.workers}")
        if set(self.controls) - set(CONTROLS):
            raise ValueError(f"cocreate.controls: unknown {sorted(set(self.controls) - set(CONTROLS))}; expected any of {list(CONTROLS)}")
        if self.sessions in self.validity_sessions:
            raise ValueError(
                f"cocreate.validity_sessions: {self.sessions!r} is the study's own session set (its controls are always in the checks)"
            )
        unknown = set(self.planners) - {"anchored", "unanchored"}
        if unknown:
            raise ValueError(f"cocreate.planners: unknown {sorted(unknown)}; expected anchored, unanchored")
