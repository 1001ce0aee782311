"""One demonstration d = (O, N^r, c, tau): scene draw, target choice, scripted strike, recording.

The episode is `horizon_steps` control ticks. Frame k is rendered before command k is applied,
so frame 0 is the pre-action frame O and commands[0:H] is the action segment tau (H, 12) rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.music.plan import Note, NotePlan
from pipeline.sim.audio import synthesize
from pipeline.sim.config import WorldConfig
from pipeline.sim.constraints import estimate_constraints
from pipeline.sim.contacts import ContactEvent
from pipeline.sim.mjcf import ARMS
from pipeline.sim.outcome import StrikeOutcome, assess_strike
from pipeline.sim.scene import Scene, sample_scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import InfeasibleStrike, ScriptedOperator, StrikePlan, home_pose


@dataclass
class Demonstration:
    """One demonstration d = (O, N^r, c, tau) as recorded: the scene, the plan and its strike, frames,
    joint states and commands (tau) per tick, contact events, the outcome and the audio."""

    episode_index: int
    seed: int
    scene: Scene
    plan: NotePlan  # N^r, with the operator's hand choice filled in
    target_tube: int
    strike: StrikePlan
    constraints: np.ndarray  # (43,) see pipeline.sim.constraints
    times_s: np.ndarray  # (H,) control tick times
    frames: np.ndarray  # (H, height, width, 3) uint8 egocentric RGB, frame k before command k
    joint_positions: np.ndarray  # (H, 12) rad, measured at each frame
    joint_velocities: np.ndarray  # (H, 12) rad/s
    commands: np.ndarray  # (H, 12) rad joint targets = tau
    events: list[ContactEvent]
    outcome: StrikeOutcome
    audio: np.ndarray  # (n,) float32 at the configured audio rate
    tube_frequencies_hz: np.ndarray  # (N,)
    tube_lengths_m: np.ndarray  # (N,)
    reachable: dict[str, list[bool]]
    scene_draws: int = 1  # scenes drawn until one had a playable tube (see run_demonstration)


def episode_rngs(seed: int, episode_index: int) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """Independent (scene, operator, audio) generators for one episode, from (seed, index) only."""
    children = np.random.SeedSequence([seed, episode_index]).spawn(3)
    return tuple(np.random.default_rng(c) for c in children)  # type: ignore[return-value]


def tempo_limit_bpm(teleop: TeleopConfig, control_hz: float) -> float:
    """Single-arm repetition limit: one approach + a two-tick drive + retreat per beat."""
    return 60.0 / (teleop.min_approach_s + 2.0 / control_hz + teleop.retreat_s)


MAX_SCENE_DRAWS = 50


class UnplayableScene(InfeasibleStrike):
    """No scene drawn for an episode had a tube the operator could strike."""


def run_demonstration(config: WorldConfig, teleop: TeleopConfig, seed: int, episode_index: int) -> Demonstration:
    """Simulate, render and record one scripted single-note demonstration.

    A scene without a playable tube (all occluded, vibrating or out of reach) or without a clean
    strike of one is replaced by the next draw of the same episode's scene generator, so the
    episode stays a function of (seed, index); `scene_draws` in the result says how many it took."""
    scene_rng, op_rng, audio_rng = episode_rngs(seed, episode_index)
    rejected: list[str] = []
    for draw in range(1, MAX_SCENE_DRAWS + 1):
        scene = sample_scene(config.rack, config.randomization, config.sound.detune_cents_max, scene_rng, config.layouts)
        with ChimeWorld(config, scene) as world:
            world.reset(home_pose(teleop))
            operator = ScriptedOperator(world, teleop, op_rng)
            prepared = _prepare_strike(world, operator, scene, world.config, teleop, op_rng)
            if isinstance(prepared, str):
                rejected.append(prepared)
                continue
            return _record(world, scene, prepared, world.config, teleop, seed, episode_index, draw, audio_rng)
    raise UnplayableScene(
        f"episode {episode_index} (seed {seed}): {MAX_SCENE_DRAWS} scene draws had no playable tube; last: {rejected[-1]}"
    )


def _prepare_strike(
    world: ChimeWorld, operator: ScriptedOperator, scene: Scene, config: WorldConfig, teleop: TeleopConfig, op_rng: np.random.Generator
):
    """(plan, target, performance, reachable) for a uniform draw among the playable tubes, or the
    reason (str) why this scene has none."""
    n = world.n_tubes
    free = [i for i in range(n) if i not in scene.occluded and i not in scene.vibrating_tubes]
    if not free:
        return f"no playable tube (occluded {list(scene.occluded)}, vibrating {list(scene.vibrating_tubes)})"
    reachable = {arm: [operator.reachable(i, arm) for i in range(n)] for arm in ARMS}
    candidates = [i for i in free if reachable["left"][i] or reachable["right"][i]]
    if not candidates:
        return f"no playable tube (free tubes {free} out of reach of both arms)"
    velocity = float(op_rng.uniform(*teleop.demo_velocity))
    tempo = float(op_rng.uniform(80.0, 140.0))
    lead_in = float(op_rng.uniform(*teleop.demo_contact_s))
    for target in op_rng.permutation(candidates):  # a uniform draw among the playable tubes
        target = int(target)
        request = NotePlan((Note(config.rack.notes[target], 0.0, 1.0, velocity),), tempo, "4/4", lead_in)
        try:
            performance = operator.perform(request, n_steps=teleop.horizon_steps)
        except InfeasibleStrike:
            continue
        plan = NotePlan((Note(config.rack.notes[target], 0.0, 1.0, velocity, performance.strikes[0].plan.arm),), tempo, "4/4", lead_in)
        return plan, target, performance, reachable
    return f"no tube of {candidates} can be struck cleanly with modes {list(teleop.modes)}"


def _record(
    world: ChimeWorld,
    scene: Scene,
    prepared,
    config: WorldConfig,
    teleop: TeleopConfig,
    seed: int,
    episode_index: int,
    scene_draws: int,
    audio_rng: np.random.Generator,
) -> Demonstration:
    plan, target, performance, reachable = prepared
    H = teleop.horizon_steps
    dt = 1.0 / config.physics.control_hz
    n = world.n_tubes
    strike = performance.strikes[0].plan
    constraints = estimate_constraints(
        n, reachable, scene.occluded, scene.vibrating_tubes, strike.arm, tempo_limit_bpm(teleop, config.physics.control_hz)
    )
    frames = np.empty((H, config.camera.height, config.camera.width, 3), dtype=np.uint8)
    positions = np.empty((H, 12))
    velocities = np.empty((H, 12))
    for k in range(H):
        frames[k] = world.render()
        positions[k] = world.joint_positions()
        velocities[k] = world.joint_velocities()
        world.step(performance.commands[k])
    events = world.events()
    outcome = assess_strike(events, target, config.contacts)
    audio = synthesize(events, world.tube_frequencies_hz, scene.vibrating, H * dt, config.sound, config.physics.audio_rate_hz, audio_rng)
    return Demonstration(
        episode_index,
        seed,
        scene,
        plan,
        target,
        strike,
        constraints,
        np.arange(H) * dt,
        frames,
        positions,
        velocities,
        performance.commands,
        events,
        outcome,
        audio,
        world.tube_frequencies_hz.copy(),
        world.tube_lengths_m.copy(),
        reachable,
        scene_draws,
    )
