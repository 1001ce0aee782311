"""Did the policy see the target tube? A perception diagnostic for held-out rack layouts (E-050).

A closed-loop miss on a new layout has two causes that look the same in Acc_a: the image feature
does not carry where the target tube is ("did not see it"), or it does and the head maps it to
the wrong strike ("saw it, missed"). This module tells them apart on the pre-action frame of each
trial — the frame the one-call policy acts on — with two read-outs:

- the policy's own: the tube nearest (horizontally) to its predicted strike's touch point, and
  the touch error (mm) from the target tube's surface (`evaluation.openloop.touch_error_m`);
- a linear probe on the frozen image feature h (B, D) (`policy.image_feature`): ridge regressions, one
  per tube slot, from h to that slot's tube axis position (x, y) in the robot frame (m), fitted on
  frames of scenes drawn from the *training* layout family (`world.layouts`, switched on here even
  where collection had it off) on a stream of its own (`PROBE_STREAM`), never a suite's scenes;
  the ridge penalty is chosen by k-fold cross-validation on those frames alone. The probe's
  position for the target slot names the tube it points at.

Per trial: `aimed` (the strike's nearest tube is the target), else `saw_missed` (the probe's
nearest tube is the target), else `not_seen`. A probe is a lower bound on what h carries
linearly; its cross-validated error on the fit layouts is reported beside every group as the
reference it is read against.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from tqdm import tqdm

from evaluation.config import ProbeConfig
from evaluation.controllers import Observation, PolicyController
from evaluation.openloop import touch_error_m
from evaluation.reporting.tables import perception_rows
from evaluation.rollout import scenario_world
from evaluation.scenarios import Scenario
from pipeline.dataset.layout import ENV_STATE_DIM, environment_state
from pipeline.sim.config import MAX_TUBES, WorldConfig
from pipeline.sim.render import SharedRenderer
from pipeline.sim.scene import Scene, sample_scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import home_pose
from pipeline.teleop.strike import StrikeTarget

PROBE_STREAM = 0x70726F62  # "prob": the first entropy word of every probe-fit scene's seed
VERDICTS = ("aimed", "saw_missed", "not_seen")


def probe_scene(world: WorldConfig, seed: int, index: int) -> Scene:
    """Probe-fit scene `index`: the training scene distribution with the training layout family."""
    rng = np.random.default_rng(np.random.SeedSequence([PROBE_STREAM, seed, index]))
    layouts = dataclasses.replace(world.layouts, enabled=True)
    return sample_scene(world.rack, world.randomization, world.sound.detune_cents_max, rng, layouts)


def tube_xy(world: ChimeWorld) -> np.ndarray:
    """(N, 2) m: each tube's axis position (x, y) at its top in the robot frame (the tubes hang
    vertically at rest, so one point names the axis horizontally)."""
    return np.array([world.tube_axis_point(i, 0.0)[:2] for i in range(world.n_tubes)])


def nearest_tube(xy: np.ndarray, tubes_xy: np.ndarray) -> int:
    """Index of the tube whose axis (tubes_xy (N, 2), m) is nearest to `xy` (2,) m horizontally."""
    return int(np.argmin(np.linalg.norm(tubes_xy - np.asarray(xy)[None], axis=1)))


class SlotProbe:
    """Per-slot ridge regressions h (D,) -> tube axis (x, y) m, on standardised features."""

    def __init__(self, config: ProbeConfig):
        self.config = config
        self.mean: np.ndarray | None = None
        self.scale: np.ndarray | None = None
        self.weights: dict[int, np.ndarray] = {}  # slot -> (D + 1, 2)
        self.alpha: dict[int, float] = {}
        self.cv_error_mm: dict[int, float] = {}

    @staticmethod
    def _solve(x: np.ndarray, y: np.ndarray, alpha: float) -> np.ndarray:
        """Ridge weights (D + 1, 2) for x (n, D) standardised, y (n, 2), the bias unpenalised."""
        xb = np.hstack([x, np.ones((len(x), 1))])
        penalty = alpha * np.eye(xb.shape[1])
        penalty[-1, -1] = 0.0
        return np.linalg.solve(xb.T @ xb + penalty, xb.T @ y)

    @staticmethod
    def _apply(x: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.hstack([x, np.ones((len(x), 1))]) @ w

    def fit(self, features: np.ndarray, slot_xy: np.ndarray, rng: np.random.Generator) -> SlotProbe:
        """features (n, D); slot_xy (n, MAX_TUBES, 2) m with NaN where a slot holds no tube."""
        self.mean = features.mean(0)
        self.scale = features.std(0) + 1e-6
        x = (features - self.mean) / self.scale
        for slot in range(MAX_TUBES):
            rows = np.flatnonzero(np.isfinite(slot_xy[:, slot, 0]))
            if len(rows) < 2 * self.config.folds:
                continue  # a slot too rarely filled to fit (e.g. only 8-tube racks have slot 7)
            folds = np.array_split(rng.permutation(rows), self.config.folds)
            errors = {}
            for alpha in self.config.ridge_alphas:
                err = []
                for k, held in enumerate(folds):
                    train = np.concatenate([f for j, f in enumerate(folds) if j != k])
                    w = self._solve(x[train], slot_xy[train, slot], alpha)
                    err.append(np.linalg.norm(self._apply(x[held], w) - slot_xy[held, slot], axis=1))
                errors[alpha] = float(np.median(np.concatenate(err)))
            best = min(errors, key=errors.get)
            self.alpha[slot], self.cv_error_mm[slot] = best, 1000.0 * errors[best]
            self.weights[slot] = self._solve(x[rows], slot_xy[rows, slot], best)
        return self

    def predict(self, feature: np.ndarray, slot: int) -> np.ndarray | None:
        """(2,) m: slot `slot`'s probed tube position from one feature (D,); None if the slot was not fitted."""
        if slot not in self.weights:
            return None
        return self._apply(((feature - self.mean) / self.scale)[None], self.weights[slot])[0]


def image_feature(controller: PolicyController, observation: Observation) -> np.ndarray:
    """The policy's frozen image feature h (D,) of an observation, float64."""
    return controller.image_feature(observation)[0].float().cpu().numpy().astype(np.float64)


def _probe_fit_set(controller, world, teleop, config: ProbeConfig, renderer, progress: bool) -> tuple[np.ndarray, np.ndarray]:
    features, slots = [], np.full((config.fit_scenes, MAX_TUBES, 2), np.nan)
    q_home = home_pose(teleop)
    env = np.zeros(ENV_STATE_DIM, dtype=np.float32)  # h reads the frame only; the plan is irrelevant to it
    for i in tqdm(range(config.fit_scenes), desc="probe fit", unit="scene", disable=not progress):
        scene = probe_scene(world, config.seed, i)
        with ChimeWorld(world, scene, renderer=renderer) as w:
            w.reset(q_home)
            features.append(image_feature(controller, Observation(w.render(), w.joint_positions(), env)))
            xy = tube_xy(w)
            slots[i, : len(xy)] = xy
    return np.stack(features), slots


def diagnose_perception(
    checkpoint: Path | str,
    scenarios: list[Scenario],
    world: WorldConfig,
    teleop: TeleopConfig,
    config: ProbeConfig | None = None,
    policy: str | None = None,
    progress: bool = False,
) -> dict:
    """{"policy", "probe": {...}, "groups": {group: summary}, "trials": [row, ...]} for a
    strike-space checkpoint on `scenarios` (errors in mm, positions in m)."""
    config = config or ProbeConfig()
    controller = PolicyController(checkpoint, policy, teleop=teleop)
    if controller.action_space != "strike":
        raise ValueError(
            f"{checkpoint}: the perception diagnostic reads a strike-space policy's touch point; {controller.name} is joint-space"
        )
    template = ChimeWorld(world, probe_scene(world, config.seed, 0))
    with SharedRenderer(template.model, world.camera.height, world.camera.width) as renderer:
        features, slots = _probe_fit_set(controller, world, teleop, config, renderer, progress)
        probe = SlotProbe(config).fit(features, slots, np.random.default_rng([PROBE_STREAM, config.seed]))
        rows = []
        for s in tqdm(scenarios, desc="perception", unit="trial", disable=not progress):
            with ChimeWorld(scenario_world(world, s), s.scene, s.distractors, renderer=renderer) as w:
                w.reset(home_pose(teleop))
                controller.begin(w, s)
                env = environment_state(s.target_tube, s.velocity, s.onset_s, s.constraints, np.array([0.0]))[0]
                observation = Observation(w.render(), w.joint_positions(), env)
                tip = StrikeTarget.from_vector(controller.predict(observation)[0]).tip_touch_m
                feature = image_feature(controller, observation)
                tubes = tube_xy(w)
                touch_mm = touch_error_m(tip, w, s.target_tube) * 1000.0
            probed = probe.predict(feature, s.target_tube)
            aim = nearest_tube(tip[:2], tubes)
            probe_tube = nearest_tube(probed, tubes) if probed is not None else None
            verdict = "aimed" if aim == s.target_tube else "saw_missed" if probe_tube == s.target_tube else "not_seen"
            rows.append(
                {
                    "group": s.group,
                    "trial": s.index,
                    "n_tubes": len(s.notes),
                    "target_tube": s.target_tube,
                    "trained_layout": s.trained_layout,
                    "aim_tube": aim,
                    "touch_error_mm": round(float(touch_mm), 2),
                    "probe_tube": probe_tube,
                    "probe_error_mm": None if probed is None else round(1000.0 * float(np.linalg.norm(probed - tubes[s.target_tube])), 2),
                    "verdict": verdict,
                }
            )
    template.close()
    groups = {}
    for name in dict.fromkeys(r["group"] for r in rows):
        g = [r for r in rows if r["group"] == name]
        probed = [r["probe_error_mm"] for r in g if r["probe_error_mm"] is not None]
        groups[name] = {
            "n": len(g),
            "trained_layout": all(r["trained_layout"] for r in g),
            "aimed": sum(r["verdict"] == "aimed" for r in g) / len(g),
            "probe_finds_target": sum(r["probe_tube"] == r["target_tube"] for r in g) / len(g),
            "probe_error_mm_median": float(np.median(probed)) if probed else None,
            "touch_error_mm_median": float(np.median([abs(r["touch_error_mm"]) for r in g])),
            "verdicts": {v: sum(r["verdict"] == v for r in g) for v in VERDICTS},
        }
    return {
        "policy": controller.name,
        "seed": controller.training_seed,
        "probe": {
            "feature": "image feature h (policy.image_feature), frozen",
            "feature_dim": int(features.shape[1]),
            "fit_scenes": config.fit_scenes,
            "fit_layouts": dataclasses.asdict(dataclasses.replace(world.layouts, enabled=True)),
            "cv_error_mm_by_slot": {str(k): round(v, 2) for k, v in probe.cv_error_mm.items()},
            "alpha_by_slot": {str(k): v for k, v in probe.alpha.items()},
        },
        "groups": groups,
        "trials": rows,
    }


def perception_table(result: dict) -> str:
    """Markdown: one row a group — the policy aims at the target, the probe finds it, the verdicts."""
    cv = result["probe"]["cv_error_mm_by_slot"]
    header, rows = perception_rows(result)
    lines = [
        f"Perception diagnostic, {result['policy']} seed {result['seed']}: on each trial's pre-action frame, does the policy's strike "
        "aim at the target tube (nearest tube to its touch point), and does a linear probe on its frozen image feature find that "
        f"tube? Probe fitted on {result['probe']['fit_scenes']} frames of training-family layouts (cross-validated error on them: "
        f"median {np.median(list(cv.values())):.1f} mm over slots).",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(row) + " |" for row in rows),
    ]
    return "\n".join(lines) + "\n"
