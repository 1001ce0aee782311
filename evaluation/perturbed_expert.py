"""The scripted expert with a known imperfection: the rungs of the learnability ladder.

Each perturbation answers "how precise must a policy be?": the expert plans for a rack that is
mis-located by a fixed distance (a perception error), adds a constant per-joint offset to its
commands (an action-regression error), or plans for the nominal rack pose whatever the image
shows ("blind": what a policy that ignores the frame can reach at best), or plans for the rack
where a perfect image detector that assumes the nominal camera would put it ("camera_blind":
the rack's pose in the jittered camera's frame, re-expressed from the nominal camera; what a
policy reaches that localises the rack in the image but ignores the camera's own jitter, which
only the arms and the room reveal). The perturbation is drawn from the trial's seed, so a rung
is the same set of errors for every run.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from evaluation.controllers import ExpertController, Observation
from pipeline.sim.config import WorldConfig
from pipeline.sim.mjcf import camera_pose
from pipeline.sim.scene import tube_lengths_m
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import InfeasibleStrike, home_pose


@dataclass(frozen=True)
class ExpertPerturbation:
    """One rung below the expert: what it gets wrong (rack position error in m, constant joint offset in rad) or
    ignores (the rack pose, the camera's jitter)."""

    rack_error_m: float = 0.0  # the expert plans for the rack shifted this far, in a random horizontal direction
    joint_offset_rad: float = 0.0  # std of a constant offset N(0, sigma) added to each joint's commands
    blind: bool = False  # plan for the nominal rack pose (offset 0, yaw 0), ignoring the scene's
    camera_blind: bool = False  # plan for the rack as seen through the nominal camera (the camera's jitter ignored)

    def __post_init__(self) -> None:
        if self.rack_error_m < 0 or self.joint_offset_rad < 0:
            raise ValueError(
                f"perturbation sizes must be >= 0, got rack_error_m={self.rack_error_m}, joint_offset_rad={self.joint_offset_rad}"
            )

    @property
    def name(self) -> str:
        """The rung's name, e.g. "expert_rack_error_20mm" ("expert" when nothing is perturbed)."""
        parts = []
        if self.blind:
            parts.append("blind")
        if self.camera_blind:
            parts.append("camera_blind")
        if self.rack_error_m:
            parts.append(f"rack_error_{self.rack_error_m * 1000:g}mm")
        if self.joint_offset_rad:
            parts.append(f"joint_offset_{self.joint_offset_rad:g}rad")
        return "expert_" + "_".join(parts) if parts else "expert"

    def belief_scene(self, scene, rng: np.random.Generator, world: WorldConfig):
        """The scene the expert plans for."""
        if self.blind:
            return dataclasses.replace(scene, rack_offset_m=(0.0, 0.0, 0.0), rack_yaw_deg=0.0)
        if self.camera_blind:
            offset, yaw = rack_seen_from_nominal_camera(scene, world)
            return dataclasses.replace(
                scene, rack_offset_m=offset, rack_yaw_deg=yaw, camera_offset_m=(0.0, 0.0, 0.0), camera_lookat_offset_m=(0.0, 0.0, 0.0)
            )
        if self.rack_error_m:
            angle = float(rng.uniform(0.0, 2.0 * math.pi))
            x, y, z = scene.rack_offset_m
            return dataclasses.replace(
                scene, rack_offset_m=(x + self.rack_error_m * math.cos(angle), y + self.rack_error_m * math.sin(angle), z)
            )
        return scene


def rack_seen_from_nominal_camera(scene, world: WorldConfig) -> tuple[tuple[float, float, float], float]:
    """(rack offset (3,) m, yaw deg) that puts the rack, seen from the nominal camera, where the
    scene's jittered camera sees it: T_nominal · T_jittered⁻¹ · T_rack, its rotation reduced to yaw
    (the camera's roll and pitch jitter are about a degree) and its translation chosen so the
    centre of the tubes (the struck region) lands exactly where it is seen."""
    jittered_p, jittered_r = camera_pose(world.camera, scene.camera_offset_m, scene.camera_lookat_offset_m)
    nominal_p, nominal_r = camera_pose(world.camera)
    to_nominal = nominal_r @ jittered_r.T
    centre = np.array([0.0, 0.0, -(world.rack.hang_gap_m + float(np.mean(tube_lengths_m(world.rack, scene))) / 2.0)])  # rack frame
    rack_p = np.asarray(world.rack.position_m) + np.asarray(scene.rack_offset_m)
    seen_r = to_nominal @ _yaw_matrix(scene.rack_yaw_deg)
    seen_yaw = math.degrees(math.atan2(seen_r[1, 0], seen_r[0, 0]))
    seen_centre = to_nominal @ (rack_p + _yaw_matrix(scene.rack_yaw_deg) @ centre - jittered_p) + nominal_p
    offset = seen_centre - _yaw_matrix(seen_yaw) @ centre - np.asarray(world.rack.position_m)
    return tuple(float(v) for v in offset), seen_yaw


def _yaw_matrix(yaw_deg: float) -> np.ndarray:
    yaw = math.radians(yaw_deg)
    return np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])


class PerturbedExpertController(ExpertController):
    """The expert planning in a believed scene (its own copy of the world) and/or with joint offsets."""

    def __init__(self, teleop: TeleopConfig, perturbation: ExpertPerturbation):
        super().__init__(teleop)
        self.perturbation = perturbation
        self.name = perturbation.name
        self._offset = np.zeros(12)
        self._segment: np.ndarray | None = None  # planned in the believed world (None: the true world plans in act)

    def begin(self, world: ChimeWorld, scenario) -> None:
        """Plan the note on the scene the perturbation believes (a world built from it), and draw the trial's
        joint offset."""
        rng = np.random.default_rng([scenario.seed, 23])
        belief = self.perturbation.belief_scene(scenario.scene, rng, world.config)
        self._offset = rng.normal(0.0, self.perturbation.joint_offset_rad, 12) if self.perturbation.joint_offset_rad else np.zeros(12)
        if belief == scenario.scene:
            super().begin(world, scenario)
            self._segment = None
            return
        with ChimeWorld(world.config, belief) as believed:
            believed.reset(home_pose(self.teleop))
            super().begin(believed, scenario)
            try:  # plan now, while the believed world is open
                self._segment = self._operator.perform(self._plan, n_steps=self.teleop.horizon_steps).commands
            except InfeasibleStrike:
                self._segment = np.tile(home_pose(self.teleop), (self.teleop.horizon_steps, 1))

    def act(self, observation: Observation) -> np.ndarray:
        """The segment planned in `begin` (or the expert's own) plus the trial's joint offset, (T, 12) rad."""
        segment = self._segment if self._segment is not None else super().act(observation)
        return segment + self._offset
