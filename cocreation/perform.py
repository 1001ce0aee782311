"""A planned response performed note by note by a controller, and what a listener hears.

Each response note is one closed-loop trial (`evaluation.rollout.run_trial`) in the session's
scene (`note_scenario`, shared with the live loop): from the home pose, target = the note's tube
on the scene's own rack, hand = the plan's hand unless only the other arm reaches the tube,
dynamic = the note's velocity, planned contact `NOTE_LEAD_S` after the trial's pre-action frame. The trial's
contact events are shifted so that the planned contact lands on the note's time in the
performance; a late, missing, wrong or muted strike therefore stays late, missing, wrong or
muted in the heard audio. The human part (the seed; in concerto sessions the seed repeated under
the response) is played as clean strikes. One synthesis of all events gives the clip.
Simplification: every note starts from the home pose in the session's initial scene (tubes
set swinging by earlier notes are not carried over).
"""

from __future__ import annotations

import numpy as np

from cocreation.controls import ControlNote, clean_strikes
from evaluation.config import RolloutConfig
from evaluation.rollout import run_trial
from evaluation.scenarios import Scenario
from pipeline.music.plan import NotePlan
from pipeline.sim.audio import excitations_from_events, synthesize
from pipeline.sim.config import WorldConfig
from pipeline.sim.constraints import estimate_constraints
from pipeline.sim.contacts import ContactEvent
from pipeline.sim.mjcf import ARMS
from pipeline.sim.scene import Scene, scene_rack, tube_frequencies_hz
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.demo import tempo_limit_bpm
from pipeline.teleop.operator import ScriptedOperator, home_pose

NOTE_LEAD_S = 0.75  # planned contact time within each note's trial (inside the demonstrations' 0.65-0.9 s)


def scene_notes(world_config: WorldConfig, scene: Scene) -> tuple[str, ...]:
    """The notes of the rack `scene` is played on, in tube-slot order: its drawn layout's, else `world.rack`'s."""
    return scene_rack(world_config.rack, scene).notes


def note_scenario(
    world_config: WorldConfig,
    teleop: TeleopConfig,
    scene: Scene,
    reachable: dict[str, list[bool]],
    *,
    suite: str,
    index: int,
    seed: int,
    pitch: str,
    hand: str | None,
    velocity: float,
    lead_s: float,
    tempo_bpm: float,
) -> Scenario:
    """One planned note as a closed-loop trial in `scene` (the co-creation study's and the live loop's one builder).

    The target is the tube that sounds `pitch` on the scene's own rack (`scene_notes`); the arm is
    the plan's `hand`, else the one on the tube's half of the rack, and the other arm where only that
    one reaches the tube (`reachable`: the robot's own kinematics, per arm and tube slot). `lead_s`:
    planned contact time (s) after the trial's pre-action frame; `velocity` in 0..1; `index` and
    `seed` give the trial its own noise stream.
    """
    rack = scene_notes(world_config, scene)
    if pitch not in rack:
        raise ValueError(f"note {pitch!r} is not on the scene's rack {list(rack)}")
    target = rack.index(pitch)
    hand = hand or ("left" if target >= len(rack) / 2 else "right")
    other = "right" if hand == "left" else "left"
    if not reachable[hand][target] and reachable[other][target]:
        hand = other
    constraints = estimate_constraints(
        len(rack), reachable, scene.occluded, scene.vibrating_tubes, hand, tempo_limit_bpm(teleop, world_config.physics.control_hz)
    )
    trial_seed = int(np.random.SeedSequence([seed, index]).generate_state(1)[0])
    return Scenario(suite, "note", index, trial_seed, rack, scene, (), target, hand, velocity, lead_s, tempo_bpm, constraints, "")


def reachability(world_config: WorldConfig, scene: Scene, teleop: TeleopConfig) -> dict[str, list[bool]]:
    """Per arm, which tubes of `scene` its IK reaches from the home pose (the robot's own model on the scene's
    rack)."""
    with ChimeWorld(world_config, scene) as world:
        world.reset(home_pose(teleop))
        operator = ScriptedOperator(world, teleop, np.random.default_rng(0))
        return {arm: [operator.reachable(i, arm) for i in range(world.n_tubes)] for arm in ARMS}


def human_events(notes: tuple[str, ...], onsets_s: list[float], rack_notes: tuple[str, ...]) -> list[ContactEvent]:
    """Clean strikes of the human's part (mid-height, mezzo)."""
    return clean_strikes([ControlNote(t, n, 0.5) for n, t in zip(notes, onsets_s)], rack_notes)


def _shift(event: ContactEvent, dt: float) -> ContactEvent:
    return ContactEvent(
        event.kind,
        event.arm,
        event.tube,
        event.other,
        event.t_start_s + dt,
        event.t_end_s + dt,
        event.impulse_ns,
        event.point_m,
        event.contact_fraction,
        event.approach_speed_mps,
        event.muted,
    )


def sounded(events: list[ContactEvent], rack: tuple[str, ...]) -> list[tuple[float, str]]:
    """(time s, note) of every tube the events set sounding, as the synthesis excites them (a strike its tube, a clink both)."""
    return [(x.t_s, rack[x.tube]) for x in excitations_from_events(events, 1.0)]


def perform(
    controller,
    world_config: WorldConfig,
    teleop: TeleopConfig,
    scene: Scene,
    response: NotePlan,
    human: list[ContactEvent],
    reachable: dict[str, list[bool]],
    seed: int,
    rollout: RolloutConfig = RolloutConfig(),
) -> tuple[np.ndarray, list[dict]]:
    """(clip audio (n,) float32, one row per response note). `response.lead_in_s` places beat 0.
    A row's `sounded` lists every tube its trial set sounding (time in the clip s, note)."""
    rack = scene_notes(world_config, scene)
    events = list(human)
    rows = []
    for k, note in enumerate(response.notes):
        scenario = note_scenario(
            world_config,
            teleop,
            scene,
            reachable,
            suite="cocreate",
            index=k,
            seed=seed,
            pitch=note.pitch,
            hand=note.hand,
            velocity=note.velocity,
            lead_s=NOTE_LEAD_S,
            tempo_bpm=response.tempo_bpm,
        )
        row, _, note_events = run_trial(world_config, teleop, scenario, controller, rollout)
        planned_s = response.onset_s(note)
        shifted = [_shift(e, planned_s - NOTE_LEAD_S) for e in note_events]
        events += shifted
        rows.append(
            {
                "note": k,
                "pitch": note.pitch,
                "hand": scenario.hand,
                "planned_s": planned_s,
                "success": row.success,
                "reason": row.reason,
                "timing_error_s": row.timing_error_s,
                "label": row.label,
                "first_call_latency_s": row.first_call_latency_s,
                "sounded": sounded(shifted, rack),
            }
        )
    return synthesize_clip(events, world_config, scene, response.lead_in_s, np.random.default_rng([seed, 99])), rows


def synthesize_clip(
    events: list[ContactEvent], world_config: WorldConfig, scene: Scene, lead_in_s: float, rng: np.random.Generator
) -> np.ndarray:
    """The heard clip (n,) float32: one synthesis of every contact in `scene`, until 0.5 s after
    the last contact ends (at least after the lead-in)."""
    end = max([e.t_end_s for e in events] + [lead_in_s]) + 0.5
    return synthesize(
        events,
        tube_frequencies_hz(world_config.rack, scene),
        scene.vibrating,
        end,
        world_config.sound,
        world_config.physics.audio_rate_hz,
        rng,
    )
