"""One live co-creation interaction in the simulator (`copolicy live`), in simulated real time.

The human's seed arrives as audio in chunks of `chunk_s` on a virtual clock. At the commit time
the robot transcribes what it has heard, plans (instruction + heard seed -> response N^r), and
schedules the response on the seed's beat grid; every compute step (transcription, planning,
each policy call) advances the clock by its measured wall time. Each response note is then one
closed-loop trial (`evaluation.rollout.run_trial`: the policy is called on the frame, the
demonstrations' controller executes its output). The robot issues each call ahead of the note's
motion by the call latency it measured in the sound check, one call at a time (a call waits for
the previous one to return); the motion starts at its command time, or when the call returns if
that is later, and the trial's contacts are placed on the timeline from there. So a policy whose
call is slower than the sound check measured, or slower than the gap between notes, strikes late.

Commit rules: `end` waits until the seed's end has arrived; `anticipate` commits on the last
chunk that has arrived by the latest time that still reaches the first beat after the seed
(target - the demonstrations' shortest command-to-contact lead - the compute margin - the
policy call), so notes after the commit are not planned from
(the timeline says how many). If nothing has been heard at the commit time (a margin so large
that it asks for a commit before the first note), the robot keeps listening until a note is.
The response's first note goes on the first beat the robot can
still make; later notes keep their planned beat offsets.
Simplification (as in `cocreation.perform`): every note starts from the home pose in
the interaction's initial scene.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from cocreation.perform import NOTE_LEAD_S, _shift, human_events, note_scenario, scene_notes, synthesize_clip
from cocreation.planner.request import PlanRequest
from cocreation.planner.variation import respond
from evaluation.config import RolloutConfig
from evaluation.rollout import run_trial
from pipeline.music.instrument import Instrument
from pipeline.music.transcribe import transcribe
from pipeline.sim.config import WorldConfig
from pipeline.sim.contacts import ContactEvent
from pipeline.sim.scene import Scene
from pipeline.teleop.config import TeleopConfig

COMMIT_RULES = ("anticipate", "end")
WARM_UP_INDEX = 9999  # the scenario index (noise stream) of the warm-up call


@dataclass(frozen=True)
class LiveConfig:
    """The live loop's settings: tempo and lead-in of the beat grid, the seed's chunk length (s), the commit rule
    and its margins."""

    tempo_bpm: float = 120.0  # the seed's beat grid and the response's tempo
    lead_in_s: float = 0.5  # beat 0 of the grid (the human's first note when the seed is synthesised)
    chunk_s: float = 0.05  # the seed audio arrives in chunks of this length
    commit: str = "anticipate"  # one of COMMIT_RULES
    commit_margin_s: float | None = (
        None  # time reserved for transcription + planning after the commit; None: 1.5x their warm-up time + 20 ms
    )
    on_beat_tolerance_s: float = 0.05  # |first contact - target beat| within this: "on the next beat"

    def __post_init__(self) -> None:
        if self.commit not in COMMIT_RULES:
            raise ValueError(f"commit: expected one of {COMMIT_RULES}, got {self.commit!r}")
        if not 20 <= self.tempo_bpm <= 300:
            raise ValueError(f"tempo_bpm: expected 20..300, got {self.tempo_bpm}")
        if self.chunk_s <= 0:
            raise ValueError(f"chunk_s: expected > 0, got {self.chunk_s}")

    @property
    def beat_s(self) -> float:
        """Seconds per beat."""
        return 60.0 / self.tempo_bpm

    def next_beat_after(self, t_s: float) -> float:
        """The first grid beat strictly after `t_s` (s)."""
        return self.lead_in_s + float(np.floor((t_s - self.lead_in_s) / self.beat_s + 1e-6) + 1) * self.beat_s

    def beat_at_or_after(self, t_s: float) -> float:
        """The first beat of the grid at or after `t_s` (s)."""
        return self.lead_in_s + float(np.ceil((t_s - self.lead_in_s) / self.beat_s - 1e-6)) * self.beat_s


@dataclass
class LiveResult:
    """What the live loop produced: the human's seed and the robot's answer as heard, the sample rate (Hz), the
    timeline and the human's notes (pitch, onset s)."""

    audio: np.ndarray  # (n,) float32: the human seed and the robot's response as heard
    sample_rate: int
    timeline: dict  # see `run_live`
    human_notes: list[tuple[str, float]] = field(default_factory=list)  # (pitch, onset s) of the whole seed as heard
    robot_notes: list[tuple[str, float, float]] = field(default_factory=list)  # (pitch, contact s, velocity 0..1)


class SlowedController:
    """`inner`, with each `act` call taking at least `call_s` seconds of wall time: a timing proxy
    for a policy that strikes like `inner` but thinks as long as a slower one."""

    def __init__(self, inner, call_s: float):
        self.inner, self.call_s = inner, call_s
        self.name, self.mode, self.n_action_steps = f"{inner.name}@{call_s * 1e3:.0f}ms", inner.mode, inner.n_action_steps
        self.training_seed = inner.training_seed

    def begin(self, world, scenario) -> None:
        """The inner controller's `begin`."""
        self.inner.begin(world, scenario)

    def act(self, observation) -> np.ndarray:
        """The inner controller's segment, returned no sooner than `call_s` after the call."""
        start = time.perf_counter()
        segment = self.inner.act(observation)
        time.sleep(max(0.0, self.call_s - (time.perf_counter() - start)))
        return segment


def synthesize_seed(
    notes: tuple[str, ...], beats: tuple[float, ...], world_config: WorldConfig, scene: Scene, config: LiveConfig, rng: np.random.Generator
) -> tuple[np.ndarray, float, list[ContactEvent]]:
    """(audio, seed end s, events) of the human playing `notes` (durations `beats`) from beat 0."""
    onsets = config.lead_in_s + np.concatenate([[0.0], np.cumsum(beats)[:-1]]) * config.beat_s
    events = human_events(notes, list(onsets), scene_notes(world_config, scene))
    end_s = config.lead_in_s + float(np.sum(beats)) * config.beat_s
    audio = synthesize_clip(events, world_config, scene, end_s, rng)
    return audio, end_s, events


@dataclass(frozen=True)
class SoundCheck:
    """What the robot measured before the human played: its policy call latency, the lag of the
    mallet's touch sensor behind a planned contact, and the compute margin it keeps after the commit (s)."""

    call_estimate_s: float
    lag_s: float
    margin_s: float


@dataclass(frozen=True)
class Commit:
    """What the robot had heard when it committed: the transcribed notes, the commit time on the
    interaction's clock (s) and the transcription's wall time (s)."""

    heard: list
    commit_s: float
    transcribe_s: float
    planned_s: float  # the commit time the rule asked for


def _playable_tube(rack: tuple[str, ...], scene: Scene, reachable: dict[str, list[bool]]) -> int:
    """The middle one of the tubes an arm reaches that are neither occluded nor vibrating."""
    playable = [
        i
        for i in range(len(rack))
        if (reachable["left"][i] or reachable["right"][i]) and i not in scene.occluded and i not in scene.vibrating_tubes
    ]
    if not playable:
        raise ValueError("live: no tube of the scene is playable (every one is occluded, vibrating or out of reach)")
    return playable[len(playable) // 2]


def sound_check(controller, parser, scenario, rack, instrument, world_config, teleop, scene, reachable, config, rollout) -> SoundCheck:
    """Before the human plays, as a loaded policy is warmed up: one strike of a playable tube (its
    call latency and the touch sensor's lag), the planner's models loaded, then one warm
    transcription + plan timed for the commit margin (`config.commit_margin_s` when given)."""
    lead_min = teleop.demo_contact_s[0]
    check = _playable_tube(rack, scene, reachable)
    warm, warm_audio, _ = run_trial(
        world_config,
        teleop,
        scenario(index=WARM_UP_INDEX, pitch=rack[check], hand=None, velocity=0.5, lead_s=NOTE_LEAD_S),
        controller,
        rollout,
    )
    lag_s = float(np.clip(warm.strike_time_s - NOTE_LEAD_S, 0.0, lead_min / 2)) if warm.strike_time_s >= 0 else 0.0
    warm_request = PlanRequest("play a short answer", (rack[0], rack[-1]), (1.0, 1.0), rack)
    parser.parse(warm_request)  # loads the planner's models before the human plays
    start = time.perf_counter()  # then times one warm transcription + plan, for the commit margin
    transcribe(warm_audio, world_config.physics.audio_rate_hz, config.tempo_bpm, instrument)
    respond(parser.parse(warm_request).plan, warm_request.seed_notes, warm_request.seed_durations_beats)
    margin_s = config.commit_margin_s if config.commit_margin_s is not None else 1.5 * (time.perf_counter() - start) + 0.02
    return SoundCheck(float(warm.first_call_latency_s), lag_s, margin_s)


def listen_until_commit(
    seed_audio: np.ndarray, seed_rate: int, seed_end_s: float, target_s: float, check: SoundCheck, lead_min_s: float, instrument, config
) -> Commit:
    """The stream: chunk k has arrived at k * chunk_s. `end` commits on the first chunk at or after
    the seed's end; `anticipate` on the last one that has arrived by its deadline (`target_s` less
    the lag, the shortest lead, the margin and the call). If no seed note has been heard yet (a slow
    machine measured a margin that asks for a commit before the first note), it keeps listening."""
    if config.commit == "end":
        want_commit = seed_end_s
    else:
        want_commit = min(seed_end_s, target_s - check.lag_s - lead_min_s - check.margin_s - check.call_estimate_s)
    chunk_samples = config.chunk_s * seed_rate
    chunks = int(np.ceil(len(seed_audio) / chunk_samples))
    position = want_commit * seed_rate / chunk_samples
    first_chunk = int(np.ceil(position - 1e-6)) if config.commit == "end" else int(np.floor(position + 1e-6))
    heard, arrived, transcribe_s = [], 0, 0.0
    for k in range(min(max(first_chunk, 1), chunks), chunks + 1):
        arrived = min(len(seed_audio), int(round(k * chunk_samples)))
        start = time.perf_counter()
        heard = transcribe(seed_audio[:arrived], seed_rate, config.tempo_bpm, instrument)
        transcribe_s = time.perf_counter() - start
        if heard:
            break
    commit_s = arrived / seed_rate
    if not heard:
        raise ValueError(f"live: no seed notes heard in the {commit_s:.2f} s of the seed audio")
    return Commit(heard, commit_s, transcribe_s, want_commit)


def plan_response(parser, instruction: str, heard: list, rack: tuple[str, ...], scene: Scene, reachable, tempo_bpm: float):
    """(the parsed plan, the response N^r, the heard seed notes, the planning wall time s) from what was heard."""
    start = time.perf_counter()
    seed_notes = tuple(n.note for n in heard)
    durations = tuple(max(n.duration_beats, 0.25) for n in heard)
    unreachable = tuple(n for i, n in enumerate(rack) if not (reachable["left"][i] or reachable["right"][i]))
    parsed = parser.parse(
        PlanRequest(
            instruction,
            seed_notes,
            durations,
            rack,
            tuple(rack[i] for i in scene.occluded),
            tuple(rack[i] for i in scene.vibrating_tubes),
            unreachable,
            tempo_bpm,
        )
    )
    response = respond(parsed.plan, seed_notes, durations).plan
    return parsed, response, seed_notes, time.perf_counter() - start


def perform_response(
    controller, scenario, response, rack, first_s: float, ready_s: float, check: SoundCheck, teleop, world_config, config, rollout
):
    """Each response note as one closed-loop trial placed on the timeline: the first note's lead
    stretched to what is left before its beat, calls issued the sound check's latency ahead of their
    motion, one call at a time. Returns (one row per note, the robot's contacts, its struck notes)."""
    lead_min, lead_max = teleop.demo_contact_s
    first_beats = min(n.onset_beats for n in response.notes)
    rows, robot_events, robot_notes = [], [], []
    calls_free_s = ready_s  # policy calls run one at a time, from the end of planning
    for k, note in enumerate(sorted(response.notes, key=lambda n: n.onset_beats)):
        planned_s = first_s + (note.onset_beats - first_beats) * config.beat_s
        lead_s = float(np.clip(planned_s - check.lag_s - ready_s - check.call_estimate_s, lead_min, lead_max)) if k == 0 else NOTE_LEAD_S
        command_s = planned_s - check.lag_s - lead_s  # the motion's start, aimed so that the strike, lag included, sounds at planned_s
        call_s = max(command_s - check.call_estimate_s, calls_free_s)  # issued the sound check's latency ahead
        row, _, events = run_trial(
            world_config,
            teleop,
            scenario(index=k, pitch=note.pitch, hand=note.hand, velocity=note.velocity, lead_s=lead_s),
            controller,
            rollout,
        )
        calls_free_s = call_s + float(row.first_call_latency_s)
        starts_s = max(command_s, calls_free_s)  # the segment runs at its command time, or once the call has returned
        robot_events += [_shift(e, starts_s) for e in events]
        contact_s = starts_s + row.strike_time_s if row.strike_time_s >= 0 else None
        if contact_s is not None and row.first_tube >= 0:
            robot_notes.append((rack[row.first_tube], contact_s, note.velocity))
        rows.append(
            {
                "note": k,
                "pitch": note.pitch,
                "beats_after_first": note.onset_beats - first_beats,
                "planned_s": planned_s,
                "command_s": command_s,
                "call_s": call_s,
                "call_latency_s": float(row.first_call_latency_s),
                "start_s": starts_s,
                "contact_s": contact_s,
                "timing_error_s": None if contact_s is None else contact_s - planned_s,
                "success": bool(row.success),
                "reason": row.reason,
                "struck": rack[row.first_tube] if row.first_tube >= 0 else None,
            }
        )
    return rows, robot_events, robot_notes


def run_live(
    controller,
    parser,
    instruction: str,
    seed_audio: np.ndarray,
    seed_rate: int,
    seed_end_s: float,
    world_config: WorldConfig,
    teleop: TeleopConfig,
    scene: Scene,
    reachable: dict[str, list[bool]],
    config: LiveConfig = LiveConfig(),
    seed: int = 0,
    rollout: RolloutConfig = RolloutConfig(),
) -> LiveResult:
    """Run one interaction. `seed_audio` (n,) at `seed_rate` Hz holds the human's seed on the grid
    of `config` (beat 0 at `lead_in_s`), ending at `seed_end_s`. Times in the timeline are seconds
    on the interaction's clock (0 = the first sample of the seed audio)."""
    rack = scene_notes(world_config, scene)
    instrument = Instrument.nominal(rack)
    scenario = partial(note_scenario, world_config, teleop, scene, reachable, suite="live", seed=seed, tempo_bpm=config.tempo_bpm)
    lead_min = teleop.demo_contact_s[0]
    target_s = config.next_beat_after(seed_end_s)
    check = sound_check(controller, parser, scenario, rack, instrument, world_config, teleop, scene, reachable, config, rollout)
    commit = listen_until_commit(seed_audio, seed_rate, seed_end_s, target_s, check, lead_min, instrument, config)
    parsed, response, seed_notes, plan_s = plan_response(parser, instruction, commit.heard, rack, scene, reachable, config.tempo_bpm)
    ready_s = commit.commit_s + commit.transcribe_s + plan_s
    first_s = config.beat_at_or_after(max(target_s, ready_s + check.call_estimate_s + lead_min + check.lag_s))
    rows, robot_events, robot_notes = perform_response(
        controller, scenario, response, rack, first_s, ready_s, check, teleop, world_config, config, rollout
    )
    robot = synthesize_clip(robot_events, world_config, scene, seed_end_s, np.random.default_rng([seed, 98]))
    rate = world_config.physics.audio_rate_hz
    human = _resample(seed_audio, seed_rate, rate)
    audio = np.zeros(max(len(human), len(robot)), np.float32)
    audio[: len(human)] += human
    audio[: len(robot)] += robot
    whole_seed = transcribe(seed_audio, seed_rate, config.tempo_bpm, instrument)
    first_contact = rows[0]["contact_s"]
    errors = [abs(r["timing_error_s"]) for r in rows if r["timing_error_s"] is not None]
    timeline = {
        "tempo_bpm": config.tempo_bpm,
        "beat_s": config.beat_s,
        "commit_rule": config.commit,
        "chunk_s": config.chunk_s,
        "seed_end_s": seed_end_s,
        "target_beat_s": target_s,
        "commit_s": commit.commit_s,
        "commit_planned_s": commit.planned_s,
        "seed_notes_heard_at_commit": list(seed_notes),
        "seed_notes_heard_in_all": [n.note for n in whole_seed],
        "seed_notes_missed_by_commit": max(0, len(whole_seed) - len(commit.heard)),
        "transcribe_ms": commit.transcribe_s * 1e3,
        "plan_ms": plan_s * 1e3,
        "policy_call_estimate_ms": check.call_estimate_s * 1e3,
        "sound_check_lag_s": check.lag_s,
        "commit_margin_s": check.margin_s,
        "ready_s": ready_s,
        "first_planned_s": first_s,
        "first_onset_s": first_contact,
        "latency_s": None if first_contact is None else first_contact - seed_end_s,
        "beats_after_target": round((first_s - target_s) / config.beat_s),
        "on_next_beat": first_contact is not None and abs(first_contact - target_s) <= config.on_beat_tolerance_s,
        "mean_abs_timing_error_s": float(np.mean(errors)) if errors else None,
        "notes_struck": sum(r["success"] for r in rows),
        "plan": parsed.plan.to_dict(),
        "response": response.to_dict(),
        "backend": parsed.backend,
        "notes": rows,
    }
    return LiveResult(audio, rate, timeline, [(n.note, n.onset_s) for n in whole_seed], robot_notes)


def _resample(audio: np.ndarray, rate: int, to_rate: int) -> np.ndarray:
    if rate == to_rate:
        return np.asarray(audio, np.float32)
    from math import gcd

    from scipy.signal import resample_poly

    g = gcd(rate, to_rate)
    return resample_poly(np.asarray(audio, np.float64), to_rate // g, rate // g).astype(np.float32)


def write_midi(path, human: list[tuple[str, float]], robot: list[tuple[str, float, float]], tempo_bpm: float, beat_s: float) -> None:
    """Two instruments at the heard times: 'human' (as transcribed) and 'robot' (contact times)."""
    import pretty_midi

    from cocreation.planner.midi import TUBULAR_BELLS
    from infra.atomic import atomic_open
    from pipeline.music.pitch import note_to_midi

    midi = pretty_midi.PrettyMIDI(initial_tempo=tempo_bpm)
    for name, notes in (("human", [(p, t, 0.5) for p, t in human]), ("robot", robot)):
        inst = pretty_midi.Instrument(program=TUBULAR_BELLS, name=name)
        for pitch, t, velocity in notes:
            inst.notes.append(
                pretty_midi.Note(velocity=int(round(20 + 107 * velocity)), pitch=note_to_midi(pitch), start=t, end=t + beat_s)
            )
        midi.instruments.append(inst)
    with atomic_open(path, "wb") as handle:
        midi.write(handle)
