"""One closed-loop trial: pre-action frame -> controller call(s) (timed) -> execution with the
demonstrations' controller (20 Hz first-order hold) -> contacts -> audio -> the listeners' recogniser (E-061) ->
Acc_a, Acc_t, error label, realised strike mode."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from evaluation.config import RolloutConfig
from evaluation.controllers import Controller, Observation
from evaluation.errors import error_label
from evaluation.scenarios import Scenario
from evaluation.strike_mode import classify_mode, travel_yaw_deg
from evaluation.trial_row import TrialRow
from pipeline.dataset.layout import environment_state
from pipeline.music.instrument import Instrument
from pipeline.music.strike_hearing import hear_strikes
from pipeline.music.tuning import tuning_accuracy
from pipeline.sim.audio import synthesize
from pipeline.sim.config import WorldConfig
from pipeline.sim.layouts import world_for_layout
from pipeline.sim.mjcf import ARMS
from pipeline.sim.outcome import assess_strike
from pipeline.sim.render import SharedRenderer
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.clearance import segment_distance
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import home_pose


class _Tracker:
    """Mallet positions per tick and the planned arm's closest approach to any tube surface."""

    def __init__(self, world: ChimeWorld, arm: str):
        self.world, self.arm = world, arm
        self.geoms = {a: world.model.geom(f"{a}_mallet").id for a in ARMS}
        self.clearance = world.config.rack.material.outer_radius_m + world.config.arms.tip_radius_m
        self.positions: list[dict[str, np.ndarray]] = []
        self.min_rack_distance_m = float("inf")

    def record(self) -> None:
        pos = {a: self.world.data.geom_xpos[g].copy() for a, g in self.geoms.items()}
        self.positions.append(pos)
        for tube in range(self.world.n_tubes):
            d = (
                segment_distance(pos[self.arm], self.world.tube_axis_point(tube, 0.0), self.world.tube_axis_point(tube, 1.0))
                - self.clearance
            )
            self.min_rack_distance_m = min(self.min_rack_distance_m, d)

    def travel(self, arm: str, t_s: float, dt: float) -> np.ndarray:
        """Mallet displacement (3,) m over the last tick that ended at or before `t_s` (before the
        touch: in the tick that holds it the arm's strike reflex already reverses the motion)."""
        k = int(np.clip(np.floor(t_s / dt + 1e-9), 1, len(self.positions) - 1))
        return self.positions[k][arm] - self.positions[k - 1][arm]


def scenario_world(world: WorldConfig, scenario: Scenario) -> WorldConfig:
    """`world` on the scenario's rack: its scene's layout (notes and spacing), else its notes."""
    if scenario.scene.layout is not None:
        return world_for_layout(world, scenario.scene.layout)
    return dataclasses.replace(world, rack=dataclasses.replace(world.rack, notes=scenario.notes))


def _closed_loop(
    world, controller: Controller, scenario: Scenario, tracker, home: np.ndarray, horizon: int, ticks: int, dt: float
) -> list[float]:
    """Drive `world` for `ticks` control ticks of `dt` s: while a segment's queue is empty (and within
    `horizon` ticks), the controller is called on the current frame, joint state and env state; the
    queue's next joint targets (12,) rad are commanded each tick, the last one held after `horizon`.
    Returns each call's wall time (s)."""
    latencies: list[float] = []
    tracker.record()
    queue: list[np.ndarray] = []
    last = home
    for tick in range(ticks):
        if tick < horizon and not queue:
            env = environment_state(scenario.target_tube, scenario.velocity, scenario.onset_s, scenario.constraints, np.array([tick * dt]))[
                0
            ]
            observation = Observation(world.render(), world.joint_positions(), env)
            start = time.perf_counter()
            segment = np.asarray(controller.act(observation), dtype=np.float64)
            latencies.append(time.perf_counter() - start)
            if segment.ndim != 2 or segment.shape[1] != 12 or len(segment) == 0:
                raise ValueError(f"{controller.name}: act() must return (T, 12) joint targets, got shape {segment.shape}")
            steps = horizon - tick if controller.mode == "keyframe" else min(controller.n_action_steps, horizon - tick)
            queue = [segment[min(k, len(segment) - 1)] for k in range(steps)]
        if tick < horizon:
            last = queue.pop(0)
        world.step(last)
        tracker.record()
    return latencies


def _realised_mode(events: list, tracker, rack_rotation: np.ndarray, dt: float):
    """(the first strike event or None, the strike mode it realised: `classify_mode` of its travel
    yaw, contact fraction and approach speed; "no_contact" without a strike)."""
    first = min((e for e in events if e.kind == "strike"), key=lambda e: e.t_start_s, default=None)
    if first is None:
        return None, "no_contact"
    yaw = travel_yaw_deg(tracker.travel(first.arm, first.t_start_s, dt), rack_rotation)
    return first, classify_mode(yaw, first.contact_fraction, first.approach_speed_mps)


def run_trial(
    world_config: WorldConfig,
    teleop: TeleopConfig,
    scenario: Scenario,
    controller: Controller,
    config: RolloutConfig = RolloutConfig(),
    renderer: SharedRenderer | None = None,
) -> tuple[TrialRow, np.ndarray, list]:
    """(the trial's row, audio (n,) float32 at the configured rate, contact events). Latencies in
    seconds. `renderer`: one GL context shared by the trials of a process (the same pixels)."""
    wc = scenario_world(world_config, scenario)
    H, dt = teleop.horizon_steps, 1.0 / wc.physics.control_hz
    with ChimeWorld(wc, scenario.scene, scenario.distractors, renderer=renderer) as world:
        world.reset(home_pose(teleop))
        controller.begin(world, scenario)
        tracker = _Tracker(world, scenario.hand)
        latencies = _closed_loop(world, controller, scenario, tracker, home_pose(teleop), H, H + config.tail_ticks, dt)
        events = world.events()
        freqs = world.tube_frequencies_hz.copy()
        rack_rotation = world.rack_rotation()
    outcome = assess_strike(events, scenario.target_tube, wc.contacts)
    duration = (H + config.tail_ticks) * dt
    audio = synthesize(
        events, freqs, scenario.scene.vibrating, duration, wc.sound, wc.physics.audio_rate_hz, np.random.default_rng([scenario.seed, 5])
    )
    heard = hear_strikes(audio, wc.physics.audio_rate_hz, scenario.tempo_bpm, Instrument(scenario.notes, tuple(float(f) for f in freqs)))
    played = [n for n in heard if n.onset_s >= config.listen_after_s]
    detected = played[0].frequency_hz if played else None
    acc_t = tuning_accuracy(detected, float(freqs[scenario.target_tube]), tuple(float(f) for f in freqs))
    first, mode = _realised_mode(events, tracker, rack_rotation, dt)
    row = TrialRow(
        **scenario.to_row(),
        controller=controller.name,
        training_seed=controller.training_seed,
        mode=controller.mode,
        success=outcome.success,
        reason=outcome.reason,
        first_tube=outcome.first_tube,
        arm_used=outcome.arm,
        impulse_ns=outcome.impulse_ns,
        strike_time_s=outcome.strike_time_s,
        timing_error_s=outcome.strike_time_s - scenario.onset_s if outcome.strike_time_s >= 0 else float("nan"),
        heard_notes=[n.note for n in heard],
        detected_hz=float("nan") if detected is None else float(detected),
        target_hz=float(freqs[scenario.target_tube]),
        acc_a=float(outcome.success),
        acc_t=float(acc_t),
        acc_product=float(outcome.success) * float(acc_t),
        label=error_label(outcome, scenario.target_tube, scenario.hand, tracker.min_rack_distance_m, config.approach_m),
        min_rack_distance_m=tracker.min_rack_distance_m,
        realised_mode=mode,
        first_contact_s=first.t_end_s - first.t_start_s if first is not None else float("nan"),  # > max_dwell_s: a push
        calls=len(latencies),
        first_call_latency_s=latencies[0],
        total_call_latency_s=float(sum(latencies)),
        n_events=len(events),
    )
    return row, audio, events
