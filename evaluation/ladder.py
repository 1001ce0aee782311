"""`copolicy diagnose ladder`: how precise must a policy be, and where does each one stand?

Rungs, all closed loop on one scenario list (default: the `validation` suite, never an
evaluation suite): the scripted expert; the expert planning for a rack mis-located by fixed
distances; the expert with constant joint offsets; the "blind" expert that plans for the nominal
rack pose; and any policy checkpoints given. Beside them, the demonstrations' consistency: how far
apart the operator's joint waypoints are for the same tube, arm and mode in scenes that differ by
at most `near_shift_m` (what a learner cannot tell apart), against the joint tolerance the
joint-offset rungs measure. Output: `ladder.json` and `ladder.md` under `out/`, each rung's
evaluation under `out/<rung>/`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evaluation.config import EvaluateConfig, LadderConfig
from evaluation.perturbed_expert import ExpertPerturbation
from infra.atomic import atomic_open, atomic_write_json
from pipeline.sim.config import WorldConfig
from pipeline.teleop.config import TeleopConfig


def expert_rungs(config: LadderConfig) -> list[ExpertPerturbation]:
    """The reference rungs in order: expert, rack errors, joint offsets, camera-blind, blind."""
    return (
        [ExpertPerturbation()]
        + [ExpertPerturbation(rack_error_m=e) for e in config.rack_errors_m]
        + [ExpertPerturbation(joint_offset_rad=s) for s in config.joint_offsets_rad]
        + ([ExpertPerturbation(camera_blind=True)] if config.camera_blind else [])
        + ([ExpertPerturbation(blind=True)] if config.blind else [])
    )


@dataclass(frozen=True)
class PolicyRung:
    """A policy on the ladder: its rung name, checkpoint and registry variant (None: the trained one)."""

    name: str
    checkpoint: str
    policy: str | None = None  # registry variant


def demonstration_consistency(world: WorldConfig, teleop: TeleopConfig, config: LadderConfig = LadderConfig()) -> dict:
    """Spread of the operator's (q_pre, q_through) waypoints for the same tube, arm and mode in two
    scenes whose racks differ by at most `near_shift_m`: per sample the max over joints of the
    absolute difference (rad). Scenes are drawn like training scenes from `config.seed`."""
    from pipeline.sim.scene import sample_scene
    from pipeline.sim.world import ChimeWorld
    from pipeline.teleop.operator import ScriptedOperator, home_pose

    rng = np.random.default_rng([config.seed, 31])
    gaps, per_mode = [], {}
    calm = dataclasses.replace(world.randomization, p_occluded=0.0, p_vibrating=0.0)
    for _ in range(config.consistency_scenes):
        scene = sample_scene(world.rack, calm, 0.0, rng)
        direction = rng.normal(size=3)
        near = dataclasses.replace(
            scene, rack_offset_m=tuple(np.asarray(scene.rack_offset_m) + config.near_shift_m * direction / np.linalg.norm(direction))
        )
        tube, arm, mode = int(rng.integers(len(world.rack.notes))), str(rng.choice(["left", "right"])), str(rng.choice(list(teleop.modes)))
        plans = []
        for s in (scene, near):
            with ChimeWorld(world, s) as w:
                w.reset(home_pose(teleop))
                plans.append(ScriptedOperator(w, teleop, np.random.default_rng(rng.integers(2**32))).plan_strike(tube, arm, mode, 0.5))
        if any(p is None for p in plans):
            continue
        gap = float(
            np.abs(
                np.concatenate([plans[0].solved.q_pre - plans[1].solved.q_pre, plans[0].solved.q_through - plans[1].solved.q_through])
            ).max()
        )
        gaps.append(gap)
        per_mode.setdefault(mode, []).append(gap)
    if not gaps:
        raise RuntimeError("demonstration consistency: no feasible strike in any sampled scene")
    return {
        "n": len(gaps),
        "near_shift_m": config.near_shift_m,
        "strike_jitter": teleop.strike_jitter,
        "median_rad": float(np.median(gaps)),
        "p90_rad": float(np.percentile(gaps, 90)),
        "max_rad": float(np.max(gaps)),
        "per_mode_median_rad": {m: float(np.median(v)) for m, v in sorted(per_mode.items())},
    }


def _reads_the_scene(checkpoint: str) -> bool:
    """True for a privileged_pose checkpoint (a reference that perceives the recorded rack pose)."""
    import json

    from training.checkpoints import model_dir_of

    return bool(json.loads((model_dir_of(checkpoint) / "config.json").read_text()).get("privileged_pose", False))


def run_ladder(
    out: Path | str,
    world: WorldConfig,
    teleop: TeleopConfig,
    evaluate_config: EvaluateConfig,
    config: LadderConfig = LadderConfig(),
    policies: tuple[PolicyRung, ...] = (),
    progress: bool = True,
    force: bool = False,
) -> dict:
    """Every rung on the same scenarios (resumable: each rung is an `evaluate` output folder)."""
    from evaluation.controller_spec import ControllerSpec
    from evaluation.evaluate import evaluate
    from evaluation.scenarios import expand, load_suite
    from infra.outputs import own_output

    out = own_output(out, "ladder", inputs=[p.checkpoint for p in policies], force=force)
    suite = load_suite(config.suite)
    scenarios = expand(suite, world, teleop, config.trials)
    rows = []
    specs = [
        (p.name, ControllerSpec("expert", perturbation=p if p != ExpertPerturbation() else None), "reference") for p in expert_rungs(config)
    ]
    specs += [
        (p.name, ControllerSpec("policy", p.checkpoint, p.policy), "privileged" if _reads_the_scene(p.checkpoint) else "policy")
        for p in policies
    ]
    for name, spec, kind in specs:
        metrics = evaluate(spec, scenarios, world, teleop, out / name, evaluate_config, progress=progress)
        rows.append(
            {
                "rung": name,
                "kind": kind,
                "n": metrics["n"],
                "acc_a": metrics["acc_a"],
                "acc": metrics["acc"],
                "reasons": metrics.get("reasons", {}),
                "labels": metrics.get("labels", {}),
            }
        )
    result = {
        "suite": suite.name,
        "suite_seed": suite.seed,
        "trials": len(scenarios),
        "rungs": rows,
        "consistency": demonstration_consistency(world, teleop, config),
    }
    atomic_write_json(out / "ladder.json", result)
    with atomic_open(out / "ladder.md", "w") as handle:
        handle.write(ladder_markdown(result))
    return result


def ladder_markdown(result: dict) -> str:
    """The ladder's result as a Markdown table (Acc_a with its CI per rung) with its consistency read-out."""
    lines = [
        f"Learnability ladder: suite `{result['suite']}` (seed {result['suite_seed']}), n = {result['trials']} trials per rung, "
        "Acc_a mean [bootstrap 95% CI].",
        "",
        "| rung | kind | Acc_a | main failures |",
        "|---|---|---|---|",
    ]
    for r in result["rungs"]:
        a = r["acc_a"]
        fails = ", ".join(f"{k} {v}" for k, v in sorted(r["reasons"].items(), key=lambda kv: -kv[1]) if k != "ok")[:80]
        lines.append(f"| {r['rung']} | {r['kind']} | {a['mean']:.2f} [{a['ci95'][0]:.2f}, {a['ci95'][1]:.2f}] | {fails or '—'} |")
    c = result["consistency"]
    lines += [
        "",
        f"Demonstration consistency (strike_jitter {c['strike_jitter']}): the operator's (q_pre, q_through) waypoints for the same "
        f"tube, arm and mode in scenes {c['near_shift_m'] * 1000:g} mm apart differ by a median {c['median_rad']:.4f} rad "
        f"(p90 {c['p90_rad']:.4f}, max {c['max_rad']:.4f}; max over joints, n = {c['n']}).",
    ]
    return "\n".join(lines) + "\n"
