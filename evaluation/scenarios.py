"""Scenario suites: files (YAML or JSON) that expand, deterministically, into evaluation trials.

A suite has a `seed` and `groups`; group g's trial j is global trial i (groups in file order),
drawn from `SeedSequence([seed, i])` exactly as a training scene is (rack pose, lighting, camera
jitter, occluded/vibrating tubes, detuning), then shifted by the group's overrides. The target
is a uniform draw among the playable tubes (neither occluded nor vibrating, reachable by an
arm) whose strike the scripted expert can plan; the hand is the expert's choice, so every trial
is feasible. `scenarios` in the file pins individual trials (target note, hand, rack pose,
occluded / vibrating tubes, seed); any field left out is drawn. Expanded trials are written in
full to the evaluation output, so every number can be traced to its scene.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from infra.config_loading import ConfigError, build_config
from pipeline.sim.config import MAX_TUBES, WorldConfig
from pipeline.sim.constraints import estimate_constraints
from pipeline.sim.distractors import Distractor, sample_distractors
from pipeline.sim.layouts import RackLayout, layout_in
from pipeline.sim.mjcf import ARMS
from pipeline.sim.scene import Scene, Vibration, sample_scene, scene_rack
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.demo import tempo_limit_bpm
from pipeline.teleop.operator import InfeasibleStrike, ScriptedOperator, StrikePlan, home_pose

SUITES_DIR = Path(__file__).parent / "suites"


@dataclass(frozen=True)
class SuiteGroup:
    """A group of a suite: its name, trials, a fixed rack (notes, spacing in m) or drawn layouts, randomisation
    overrides, and what it shifts (light, camera in m, distractors)."""

    name: str
    trials: int
    notes: tuple[str, ...] | None = None  # a fixed rack layout's notes (instrument); None = world.rack.notes
    spacing_m: float | None = None  # that layout's tube spacing (m); None = world.rack.spacing_m
    layouts: bool = False  # draw each trial's layout from world.layouts (the training layouts), as collection does
    randomization: dict[str, float] = field(default_factory=dict)  # RandomizationConfig field overrides
    light_scale: float = 1.0  # multiplies the drawn light intensity
    camera_shift_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # added to the drawn camera offset
    camera_lookat_shift_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    distractors: int = 0  # visual-only objects in view

    def __post_init__(self) -> None:
        if self.trials < 0:
            raise ConfigError(f"group {self.name!r}: trials must be >= 0, got {self.trials}")
        if self.notes is not None and not 2 <= len(self.notes) <= MAX_TUBES:
            raise ConfigError(f"group {self.name!r}: notes must list 2..{MAX_TUBES} tubes, got {len(self.notes)}")
        if self.layouts and (self.notes is not None or self.spacing_m is not None):
            raise ConfigError(f"group {self.name!r}: layouts: true draws the rack; it cannot also fix notes or spacing_m")
        if self.light_scale <= 0:
            raise ConfigError(f"group {self.name!r}: light_scale must be > 0, got {self.light_scale}")


@dataclass(frozen=True)
class PinnedScenario:
    """Fields a suite file may fix for trial `index`; None = drawn from the trial's seed."""

    index: int
    target: str | None = None  # note name
    hand: str | None = None
    rack_offset_m: tuple[float, float, float] | None = None
    rack_yaw_deg: float | None = None
    occluded: tuple[str, ...] | None = None  # note names
    vibrating: tuple[str, ...] | None = None  # note names; swing drawn from the seed
    seed: int | None = None  # replaces SeedSequence([suite seed, index])


@dataclass(frozen=True)
class Suite:
    """A scenario suite: its name, seed, groups and description (`evaluation/suites/*.yaml`)."""

    name: str
    seed: int
    groups: tuple[SuiteGroup, ...]
    description: str = ""
    scenarios: tuple[PinnedScenario, ...] = ()

    def __post_init__(self) -> None:
        names = [g.name for g in self.groups]
        if not names or len(set(names)) != len(names):
            raise ConfigError(f"suite {self.name!r}: groups must be non-empty with unique names, got {names}")
        total = sum(g.trials for g in self.groups)
        for p in self.scenarios:
            if not 0 <= p.index < total:
                raise ConfigError(f"suite {self.name!r}: scenarios index {p.index} outside 0..{total - 1}")
            if p.hand is not None and p.hand not in ARMS:
                raise ConfigError(f"suite {self.name!r}: scenarios[{p.index}].hand must be one of {ARMS}, got {p.hand!r}")

    def limited(self, max_trials_per_group: int | None) -> Suite:
        """The same suite with at most `max_trials_per_group` trials per group (smoke runs)."""
        if max_trials_per_group is None:
            return self
        groups = tuple(dataclasses.replace(g, trials=min(g.trials, max_trials_per_group)) for g in self.groups)
        keep = sum(g.trials for g in groups)
        return dataclasses.replace(self, groups=groups, scenarios=tuple(p for p in self.scenarios if p.index < keep))


@dataclass(frozen=True)
class Scenario:
    """One fully specified trial. `env_state` inputs (target, velocity, onset, c) come from here."""

    suite: str
    group: str
    index: int
    seed: int
    notes: tuple[str, ...]
    scene: Scene
    distractors: tuple[Distractor, ...]
    target_tube: int
    hand: str
    velocity: float
    onset_s: float  # planned contact time from the pre-action frame
    tempo_bpm: float
    constraints: np.ndarray  # (43,) c, as in the demonstrations
    expert_mode: str  # the strike mode the expert planned (the scenario's feasibility witness)
    trained_layout: bool = True  # the rack layout is one the collection draws (`training_layout`); False = held out

    @property
    def target_note(self) -> str:
        """The note of the target tube."""
        return self.notes[self.target_tube]

    def to_dict(self) -> dict:
        """JSON-ready, lossless (see `from_dict`)."""
        data = dataclasses.asdict(self)
        data["scene"] = self.scene.to_dict()
        data["distractors"] = [d.to_dict() for d in self.distractors]
        data["constraints"] = [float(v) for v in self.constraints]
        return data

    @classmethod
    def from_dict(cls, data: dict) -> Scenario:
        """The scenario a scenario file holds."""
        values = dict(data)
        values["notes"] = tuple(values["notes"])
        values["scene"] = Scene.from_dict(values["scene"])
        values["distractors"] = tuple(
            Distractor(d["shape"], tuple(d["position_m"]), tuple(d["size_m"]), tuple(d["rgba"])) for d in values["distractors"]
        )
        values["constraints"] = np.asarray(values["constraints"], dtype=np.float32)
        return cls(**values)

    def to_row(self) -> dict:
        """The scenario's columns of a `TrialRow`."""
        return {
            "suite": self.suite,
            "group": self.group,
            "trial": self.index,
            "seed": self.seed,
            "notes": list(self.notes),
            "target_tube": self.target_tube,
            "target_note": self.target_note,
            "hand": self.hand,
            "velocity": self.velocity,
            "onset_s": self.onset_s,
            "tempo_bpm": self.tempo_bpm,
            "expert_mode": self.expert_mode,
            "n_tubes": len(self.notes),
            "rack_spacing_m": self.scene.layout.spacing_m if self.scene.layout is not None else None,
            "trained_layout": self.trained_layout,
            "scene_json": json.dumps(self.scene.to_dict()),
            "distractors_json": json.dumps([d.to_dict() for d in self.distractors]),
            "occluded": list(self.scene.occluded),
            "vibrating": list(self.scene.vibrating_tubes),
        }


def load_suite(name_or_path: str | Path) -> Suite:
    """A built-in suite by name (evaluation/suites/<name>.yaml) or a YAML/JSON file."""
    path = Path(name_or_path)
    if not path.suffix:
        path = SUITES_DIR / f"{name_or_path}.yaml"
        if not path.exists():
            builtin = sorted(p.stem for p in SUITES_DIR.glob("*.yaml"))
            raise FileNotFoundError(f"suite {name_or_path!r}: no such built-in suite; expected one of {builtin} or a .yaml/.json file")
    if not path.exists():
        raise FileNotFoundError(f"{path}: suite file not found")
    try:
        data = json.loads(path.read_text()) if path.suffix == ".json" else yaml.safe_load(path.read_text())
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: not valid {'JSON' if path.suffix == '.json' else 'YAML'} ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping with name, seed, groups")
    try:
        return build_config(Suite, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def _group_world(world: WorldConfig, group: SuiteGroup) -> WorldConfig:
    unknown = set(group.randomization) - {f.name for f in dataclasses.fields(world.randomization)}
    if unknown:
        raise ConfigError(f"group {group.name!r}: unknown randomization field(s) {sorted(unknown)}")
    randomization = dataclasses.replace(world.randomization, **group.randomization)
    layouts = dataclasses.replace(world.layouts, enabled=group.layouts)
    return dataclasses.replace(world, randomization=randomization, layouts=layouts)


def training_layout(world: WorldConfig, layout: RackLayout) -> bool:
    """True if collection with `world` plays racks like `layout`: a draw of `world.layouts` when
    layout randomisation is on, else `world.rack`'s notes and spacing."""
    if world.layouts.enabled:
        return layout_in(world.layouts, layout)
    return tuple(layout.notes) == tuple(world.rack.notes) and abs(layout.spacing_m - world.rack.spacing_m) < 1e-9


def group_layout(world: WorldConfig, group: SuiteGroup) -> RackLayout | None:
    """The fixed rack layout of `group` (its notes and spacing over `world.rack`'s), or None when
    the group plays `world.rack` or draws its layouts."""
    if group.notes is None and group.spacing_m is None:
        return None
    notes = tuple(group.notes) if group.notes is not None else world.rack.notes
    spacing = group.spacing_m if group.spacing_m is not None else world.rack.spacing_m
    try:
        return RackLayout(notes, spacing)
    except ValueError as exc:
        raise ConfigError(f"group {group.name!r}: {exc}") from None


def _tubes(names: tuple[str, ...] | None, notes: tuple[str, ...], what: str) -> tuple[int, ...] | None:
    if names is None:
        return None
    stray = [n for n in names if n not in notes]
    if stray:
        raise ConfigError(f"scenario {what}: {stray} are not notes of the rack {list(notes)}")
    return tuple(sorted(notes.index(n) for n in names))


def _draw_scene(config: WorldConfig, group: SuiteGroup, pin: PinnedScenario | None, rng: np.random.Generator) -> Scene:
    fixed = group_layout(config, group)
    rack = config.rack if fixed is None else fixed.applied_to(config.rack)
    scene = sample_scene(rack, config.randomization, config.sound.detune_cents_max, rng, config.layouts)
    if scene.layout is None:  # the record names the rack it is played on, drawn or fixed
        scene = dataclasses.replace(scene, layout=fixed or RackLayout(config.rack.notes, config.rack.spacing_m))
    changes = {
        "light_intensity": scene.light_intensity * group.light_scale,
        "camera_offset_m": tuple(float(a + b) for a, b in zip(scene.camera_offset_m, group.camera_shift_m)),
        "camera_lookat_offset_m": tuple(float(a + b) for a, b in zip(scene.camera_lookat_offset_m, group.camera_lookat_shift_m)),
    }
    if pin is not None:
        notes = scene_rack(config.rack, scene).notes
        if pin.rack_offset_m is not None:
            changes["rack_offset_m"] = tuple(pin.rack_offset_m)
        if pin.rack_yaw_deg is not None:
            changes["rack_yaw_deg"] = pin.rack_yaw_deg
        occluded = _tubes(pin.occluded, notes, f"{pin.index}.occluded")
        if occluded is not None:
            changes["occluded"] = occluded
        vibrating = _tubes(pin.vibrating, notes, f"{pin.index}.vibrating")
        if vibrating is not None:
            swing = rng.uniform(*config.randomization.vibration_deg, len(vibrating))
            changes["vibrating"] = tuple(
                Vibration(t, float(a), float(rng.uniform(0, 180)), float(rng.uniform(0, 2 * np.pi))) for t, a in zip(vibrating, swing)
            )
    return dataclasses.replace(scene, **changes)


def _plan_target(
    world: ChimeWorld, operator: ScriptedOperator, scene: Scene, pin: PinnedScenario | None, rng: np.random.Generator, velocity: float
) -> tuple[int, StrikePlan]:
    notes = world.config.rack.notes
    if pin is not None and pin.target is not None:
        if pin.target not in notes:
            raise ConfigError(f"scenario {pin.index}.target: {pin.target!r} is not a note of the rack {list(notes)}")
        order = [notes.index(pin.target)]
    else:
        playable = [
            i
            for i in range(world.n_tubes)
            if i not in scene.occluded and i not in scene.vibrating_tubes and any(operator.reachable(i, a) for a in ARMS)
        ]
        order = [int(i) for i in rng.permutation(playable)]
    arms = (pin.hand,) if pin is not None and pin.hand is not None else ARMS
    for target in order:
        try:
            return target, operator.choose_strike(target, velocity, arms)
        except InfeasibleStrike:
            continue
    raise InfeasibleStrike(f"no feasible target among tubes {order} with arms {list(arms)}")


def expand(suite: Suite, world: WorldConfig, teleop: TeleopConfig, max_trials: int | None = None) -> list[Scenario]:
    """Every trial of the suite (the first `max_trials` if given), fully specified. Raises
    InfeasibleStrike naming the trial if a pinned scenario cannot be struck cleanly."""
    pins = {p.index: p for p in suite.scenarios}
    out, index = [], 0
    for group in suite.groups:
        config = _group_world(world, group)
        for _ in range(group.trials):
            if max_trials is not None and index >= max_trials:
                return out
            pin = pins.get(index)
            seed_seq = np.random.SeedSequence(pin.seed if pin is not None and pin.seed is not None else [suite.seed, index])
            scene_rng, task_rng, extra_rng = (np.random.default_rng(s) for s in seed_seq.spawn(3))
            scene = _draw_scene(config, group, pin, scene_rng)
            distractors = sample_distractors(group.distractors, tuple(np.add(config.rack.position_m, scene.rack_offset_m)), extra_rng)
            velocity = float(task_rng.uniform(*teleop.demo_velocity))
            tempo = float(task_rng.uniform(80.0, 140.0))
            onset = float(task_rng.uniform(*teleop.demo_contact_s))
            with ChimeWorld(config, scene, distractors) as w:
                w.reset(home_pose(teleop))
                operator = ScriptedOperator(w, teleop, task_rng)
                try:
                    target, strike = _plan_target(w, operator, scene, pin, task_rng, velocity)
                except InfeasibleStrike as exc:
                    raise InfeasibleStrike(f"suite {suite.name!r} trial {index} (group {group.name!r}): {exc}") from None
                reachable = {arm: [operator.reachable(i, arm) for i in range(w.n_tubes)] for arm in ARMS}
                notes = tuple(w.config.rack.notes)
            constraints = estimate_constraints(
                len(notes),
                reachable,
                scene.occluded,
                scene.vibrating_tubes,
                strike.arm,
                tempo_limit_bpm(teleop, config.physics.control_hz),
            )
            seed_value = int(pin.seed) if pin is not None and pin.seed is not None else int(seed_seq.generate_state(1)[0])
            out.append(
                Scenario(
                    suite.name,
                    group.name,
                    index,
                    seed_value,
                    notes,
                    scene,
                    distractors,
                    target,
                    strike.arm,
                    velocity,
                    onset,
                    tempo,
                    constraints,
                    strike.mode,
                    training_layout(world, scene.layout),
                )
            )
            index += 1
    return out


SCENARIOS_FORMAT = "copolicy-scenarios/1"


def write_scenarios(path: Path | str, suite: Suite, scenarios: list[Scenario]) -> None:
    """The expanded suite as one JSON file (what `copolicy evaluate --scenarios` reads)."""
    from infra.atomic import atomic_write_json

    atomic_write_json(
        Path(path),
        {
            "format": SCENARIOS_FORMAT,
            "suite": suite.name,
            "seed": suite.seed,
            "description": suite.description,
            "groups": [dataclasses.asdict(g) for g in suite.groups],
            "scenarios": [s.to_dict() for s in scenarios],
        },
    )


def read_scenarios(path: Path | str) -> tuple[str, list[Scenario]]:
    """(suite name, trials) from a file written by `write_scenarios`; errors name the file and trial."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: scenarios file not found; create it with `copolicy scenarios`") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != SCENARIOS_FORMAT:
        raise ConfigError(
            f"{path}: expected format {SCENARIOS_FORMAT!r}, got {data.get('format') if isinstance(data, dict) else type(data).__name__!r}"
        )
    out = []
    for i, item in enumerate(data["scenarios"]):
        try:
            out.append(Scenario.from_dict(item))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{path}: scenarios[{i}] is malformed ({type(exc).__name__}: {exc})") from None
    return data["suite"], out
