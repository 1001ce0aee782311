"""What acts in a trial: a trained policy checkpoint or the scripted expert, behind one interface.

`Controller.act(observation)` returns joint targets (T, 12) rad: the whole segment (T = H) for
`mode == "keyframe"` (executed open loop), or the next `n_action_steps` for `mode == "chunk"`
and `"refine"` (executed receding-horizon: the rollout calls again after them; a refine
controller re-predicts its strike on each frame of the approach and returns the rest of it). To evaluate your own policy,
implement `begin` and `act` and pass the object to `evaluation.rollout.run_trial`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import torch

from pipeline.dataset.layout import ENV_KEY, IMAGE_KEY, ONSET_INDEX, STATE_KEY
from pipeline.music.plan import Note, NotePlan
from pipeline.sim.mjcf import ARMS
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.ik import ArmIK
from pipeline.teleop.operator import InfeasibleStrike, ScriptedOperator, home_pose, strike_timing
from pipeline.teleop.strike import StrikeRenderer, StrikeTarget
from training.checkpoints import load_checkpoint
from training.data import AUX_POSE_KEY, AUX_SCALES, rack_pose_target
from training.policies.segment_config import REFINE_LEAD_S


@dataclass(frozen=True)
class Observation:
    """What a controller sees at a tick: the egocentric frame, the measured joint state and the note plan + c."""

    frame: np.ndarray  # (H, W, 3) uint8 egocentric RGB
    state: np.ndarray  # (12,) rad measured joint positions
    env_state: np.ndarray  # (53,) note plan + constraints, layout in pipeline.dataset.layout


class Controller(Protocol):
    """What a trial asks of whoever acts: its name, mode, actions executed per call, the
    training seed of its checkpoint (None for a scripted one), `begin` and `act`."""

    name: str
    mode: str  # "keyframe" | "chunk" | "refine"
    n_action_steps: int
    training_seed: int | None

    def begin(self, world: ChimeWorld, scenario) -> None:
        """Prepare for the trial of `scenario` in `world` (reset state; a policy's executor reads the robot's model)."""

    def act(self, observation: Observation) -> np.ndarray:
        """Joint targets (T, 12) rad for the next T ticks from what the robot observes now."""


class PolicyController:
    """A trained checkpoint: LeRobot config + safetensors weights + the saved processors.
    `policy` may name a registry variant of the trained policy (e.g. diffusion_ddim10).

    A strike-space policy (config `action_space: strike`) predicts a `StrikeTarget`; `act` renders
    it into the (H, 12) segment with the robot's own kinematics and the demonstrations' timing
    (`StrikeRenderer`, built in `begin` from the world's arm model; the scene is never read), with
    contact at the observation's planned onset. Mode "refine": every call until `REFINE_LEAD_S`
    before the planned contact predicts the strike again from the new frame and re-renders it on
    the trial's clock (the same onset; the arm's path bends toward the new estimate); later calls
    return the rest of the last rendering without a forward pass."""

    def __init__(self, checkpoint: Path | str, policy: str | None = None, device: str = "cpu", teleop: TeleopConfig | None = None):
        loaded = load_checkpoint(checkpoint, policy, device)
        self.policy, self.pre, self.post = loaded.policy, loaded.pre, loaded.post
        config, info, spec = loaded.config, loaded.info, loaded.spec
        self.name, self.mode, self.training_seed = spec.name, info["mode"], int(info["seed"])
        self.action_space = config.action_space
        self.teleop = teleop or TeleopConfig()
        self.n_action_steps = int(config.n_action_steps)
        self.horizon = int(config.horizon) if self.action_space == "joints" else self.teleop.horizon_steps
        self.parameters = sum(p.numel() for p in self.policy.parameters())
        self.privileged = bool(config.privileged_pose)
        self._renderer: StrikeRenderer | None = None
        self._pose: torch.Tensor | None = None
        self._dt: float | None = None  # control period (s) of the world in `begin`
        self._first_onset_s: float | None = None
        self._plan: np.ndarray | None = None

    def begin(self, world: ChimeWorld, scenario) -> None:
        """Reset the policy for a new trial; a strike-space policy builds its renderer from the world's arm model
        (never the scene)."""
        self.policy.reset()
        self._dt = 1.0 / world.config.physics.control_hz
        self._first_onset_s, self._plan = None, None
        if self.privileged:  # the ladder's privileged learner reads the scene's rack pose: a reference, not a policy
            if scenario is None:
                raise ValueError(f"{self.name}: a privileged_pose checkpoint needs the scenario's scene")
            self._pose = rack_pose_target(scenario.scene.to_dict())[None]
        if self.action_space == "strike":
            iks = {arm: ArmIK(world.model, arm, self.teleop.ik) for arm in ARMS}
            self._renderer = StrikeRenderer(iks, home_pose(self.teleop), strike_timing(self.teleop, world.config.physics.control_hz))

    def _batch(self, observation: Observation) -> dict[str, torch.Tensor]:
        batch = {
            IMAGE_KEY: torch.from_numpy(np.ascontiguousarray(observation.frame)).permute(2, 0, 1).float() / 255.0,
            STATE_KEY: torch.as_tensor(observation.state, dtype=torch.float32),
            ENV_KEY: torch.as_tensor(observation.env_state, dtype=torch.float32),
        }
        batch = self.pre(batch)
        if self.privileged:
            batch[AUX_POSE_KEY] = self._pose
        return batch

    @torch.no_grad()
    def predict(self, observation: Observation) -> np.ndarray:
        """The policy's raw output, unnormalised: (T, 12) rad joints or (1, 8) strike vector."""
        return self.post(self.policy.predict_action_chunk(self._batch(observation)))[0].cpu().numpy().astype(np.float64)

    def _read_out_heads(self) -> list:
        return [] if self.privileged else self.policy.aux_heads()

    @property
    def read_out_keys(self) -> tuple[str, ...]:
        """The auxiliary targets this checkpoint reads out (`read_outs`), e.g. ("aux.rack_pose",)."""
        return tuple(key for _, _, key, _ in self._read_out_heads())

    @torch.no_grad()
    def image_feature(self, observation: Observation) -> torch.Tensor:
        """The policy's image feature h (1, D) of the observation's frame (`policy.image_feature`)."""
        return self.policy.image_feature(self._batch(observation))

    @torch.no_grad()
    def read_outs(self, observation: Observation) -> dict[str, np.ndarray]:
        """The training-only auxiliary read-outs of the image feature, in physical units
        (`training.data.AUX_SCALES`): `aux.rack_pose` (4,) m, m, m, deg, `aux.camera_pose` (6,) m and
        `aux.target_tube` (2,) m (the planned tube's); empty for a checkpoint without them. A diagnostic of what the encoder perceives; no
        controller acts on it."""
        from training.policies.read_outs import apply_read_out

        heads = self._read_out_heads()
        if not heads:
            return {}
        batch = self._batch(observation)
        h = self.policy.image_feature(batch)
        return {
            key: apply_read_out(module, h, batch)[0].cpu().numpy().astype(np.float64) * np.asarray(AUX_SCALES[key])
            for _, module, key, _ in heads
        }

    def act(self, observation: Observation) -> np.ndarray:
        """Joint targets (T, 12) rad: one policy call rendered whole, or in mode "refine" a fresh call each tick
        until `REFINE_LEAD_S` before contact and the rest of the last rendering after."""
        if self.mode != "refine":
            return self.render(self.predict(observation), observation)
        onset = float(observation.env_state[ONSET_INDEX])
        if self._first_onset_s is None:
            self._first_onset_s = onset
        if self._plan is None or onset >= REFINE_LEAD_S:
            self._plan = self._render_strike(self.predict(observation), self._first_onset_s)
        tick = int(round((self._first_onset_s - onset) / self._dt))
        return self._plan[min(tick, len(self._plan) - 1) :]

    def render(self, output: np.ndarray, observation: Observation) -> np.ndarray:
        """The (T, 12) joint targets of a `predict` output: joints as they are, a strike rendered
        with the arm model and contact at the observation's planned onset."""
        if self.action_space == "joints":
            return output
        return self._render_strike(output, float(observation.env_state[ONSET_INDEX]))

    def _render_strike(self, output: np.ndarray, onset_s: float) -> np.ndarray:
        """(H, 12) rad: the strike vector `output` (1, 8) from the home pose, contact `onset_s` after its first tick."""
        if self._renderer is None:
            raise RuntimeError(
                f"{self.name}: a strike-space policy needs begin(world, scenario) before act() (it renders with the arm model)"
            )
        target = StrikeTarget.from_vector(output[0])
        return self._renderer.segment(target, onset_s, sum(self.teleop.approach_s) / 2.0, self.teleop.horizon_steps)


class ExpertController:
    """The scripted teleoperator with ground-truth scene access (the upper reference row): it
    plans the scenario's note with the scenario's hand, as in the demonstrations."""

    name, mode, training_seed = "expert", "keyframe", None

    def __init__(self, teleop: TeleopConfig):
        self.teleop = teleop
        self.n_action_steps = teleop.horizon_steps
        self.parameters = 0
        self._operator: ScriptedOperator | None = None
        self._plan: NotePlan | None = None

    def begin(self, world: ChimeWorld, scenario) -> None:
        """Plan the scenario's note with the scenario's hand on the true scene (the expert reads ground truth)."""
        self._operator = ScriptedOperator(world, self.teleop, np.random.default_rng([scenario.seed, 11]))
        self._plan = NotePlan(
            (Note(scenario.target_note, 0.0, 1.0, scenario.velocity, scenario.hand),), scenario.tempo_bpm, "4/4", scenario.onset_s
        )

    def act(self, observation: Observation) -> np.ndarray:
        """The planned segment; if no clean strike exists (possible for co-creation notes whose
        tube the assigned hand cannot reach), the arms hold the home pose (a counted miss)."""
        try:
            return self._operator.perform(self._plan, n_steps=self.teleop.horizon_steps).commands
        except InfeasibleStrike:
            return np.tile(observation.state, (self.teleop.horizon_steps, 1))
