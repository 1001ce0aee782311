"""MJCF text for one episode's chime world, generated from `WorldConfig` and a `Scene`.

Frame: x forward (towards the rack), y left, z up; the robot base is at the origin.
Collision groups (contype/conaffinity bits): mallet tips 1, tubes 2, frame and occluders 4;
only mallet–tube, mallet–frame, mallet–occluder and tube–tube pairs collide.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.sim.config import WorldConfig
from pipeline.sim.distractors import Distractor
from pipeline.sim.layouts import world_for_layout
from pipeline.sim.scene import Scene, tube_lengths_m

ARMS = ("left", "right")
JOINTS_PER_ARM = 6
# Joint axes of each arm, base to tip: shoulder yaw, shoulder pitch, elbow pitch, forearm roll,
# wrist pitch, wrist yaw. At q = 0 the arm points straight up.
JOINT_AXES = ("0 0 1", "0 1 0", "0 1 0", "0 0 1", "0 1 0", "1 0 0")
JOINT_RANGES_DEG = ((-150, 150), (-90, 135), (-150, 150), (-180, 180), (-125, 125), (-90, 90))
TOUCH_SITE_SCALE = 1.1  # the head's touch sensor zone, a sphere this much larger than the head
OCCLUDER_STANDOFF_M = 0.045  # panel distance in front of the tube axis
OCCLUDER_HALF_SIZE_M = (0.004, 0.026, 0.16)


def arm_base_position(config: WorldConfig, arm: str) -> np.ndarray:
    """World position (m) of `arm`'s base ("left" at +y, "right" at -y)."""
    side = 1.0 if arm == "left" else -1.0
    return np.array([0.0, side * config.arms.base_separation_m / 2.0, config.arms.base_height_m])


def tube_y_positions(config: WorldConfig) -> np.ndarray:
    """Tube positions along the crossbar in the rack frame (m); lowest note at +y (robot's left)."""
    n = len(config.rack.notes)
    return -(np.arange(n) - (n - 1) / 2.0) * config.rack.spacing_m


def camera_axes(position: np.ndarray, lookat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo camera x and y axes for a camera at `position` looking at `lookat` with z up."""
    forward = lookat - position
    forward /= np.linalg.norm(forward)
    x_axis = np.cross(forward, [0.0, 0.0, 1.0])
    x_axis /= np.linalg.norm(x_axis)
    y_axis = np.cross(-forward, x_axis)
    return x_axis, y_axis


def camera_pose(camera, position_offset_m=(0.0, 0.0, 0.0), lookat_offset_m=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) m and rotation (3, 3) (columns: the camera's x, y, z axes; it looks
    along -z) of a `CameraConfig` camera moved by a scene's jitter offsets."""
    position = np.asarray(camera.position_m, dtype=np.float64) + np.asarray(position_offset_m)
    lookat = np.asarray(camera.lookat_m, dtype=np.float64) + np.asarray(lookat_offset_m)
    x_axis, y_axis = camera_axes(position, lookat)
    return position, np.stack([x_axis, y_axis, np.cross(x_axis, y_axis)], axis=1)


def _v(values) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def _arm_xml(config: WorldConfig, arm: str) -> str:
    a = config.arms
    base = arm_base_position(config, arm)
    colour = "0.85 0.45 0.15 1" if arm == "left" else "0.2 0.45 0.8 1"
    links = [  # (offset from parent along z, capsule length, radius)
        (0.03, 0.06, 0.040),
        (0.07, a.upper_arm_m, 0.030),
        (a.upper_arm_m, a.forearm_m, 0.025),
        (a.forearm_m, 0.03, 0.022),
        (0.03, 0.03, 0.018),
    ]
    xml = [f'<body name="{arm}_base" pos="{_v(base)}"><geom class="visual" type="cylinder" size="0.06 0.03" rgba="0.3 0.3 0.32 1"/>']
    for j, (offset, length, radius) in enumerate(links):
        lo, hi = JOINT_RANGES_DEG[j]
        xml.append(
            f'<body name="{arm}_link{j + 1}" pos="0 0 {offset:.6g}" gravcomp="1">'
            f'<joint name="{arm}_j{j + 1}" axis="{JOINT_AXES[j]}" range="{lo} {hi}"/>'
            f'<geom class="visual" type="capsule" fromto="0 0 0 0 0 {length:.6g}" size="{radius:.6g}" rgba="{colour}"/>'
        )
    lo, hi = JOINT_RANGES_DEG[5]
    tip_z = 0.03 + a.handle_m
    xml.append(
        f'<body name="{arm}_link6" pos="0 0 0.03" gravcomp="1">'
        f'<joint name="{arm}_j6" axis="{JOINT_AXES[5]}" range="{lo} {hi}"/>'
        f'<geom class="visual" type="capsule" fromto="0 0 0 0 0 {a.handle_m:.6g}" size="0.006" rgba="0.55 0.35 0.2 1"/>'
        f'<site name="{arm}_tip" pos="0 0 {tip_z - 0.03:.6g}" size="0.005"/>'
        f'<body name="{arm}_head" pos="0 0 {tip_z - 0.03:.6g}" gravcomp="1">'
        f'<joint name="{arm}_tip_slide" type="slide" axis="0 0 1" stiffness="{a.tip_stiffness_n_m:.6g}" '
        f'damping="{a.tip_damping_ns_m:.6g}" range="{-a.tip_travel_m:.6g} {a.tip_travel_m:.6g}" armature="0"/>'
        f'<geom name="{arm}_mallet" class="mallet" type="sphere" size="{a.tip_radius_m:.6g}" mass="{a.tip_mass_kg:.6g}"/>'
        f'<site name="{arm}_head_touch" type="sphere" size="{a.tip_radius_m * TOUCH_SITE_SCALE:.6g}"/>'
        "</body></body>"
    )
    xml.append("</body>" * (len(links) + 1))
    return "".join(xml)


def build_mjcf(config: WorldConfig, scene: Scene, distractors: tuple[Distractor, ...] = ()) -> str:
    """Return the MJCF XML string of the world for `scene` (plus visual-only `distractors`), on
    the scene's rack layout where it has one."""
    config = world_for_layout(config, scene.layout)
    rack, cam, mat = config.rack, config.camera, config.rack.material
    lengths = tube_lengths_m(rack, scene)
    ys = tube_y_positions(config)
    half_span = abs(ys[0]) + rack.frame_post_offset_m
    rack_pos = np.asarray(rack.position_m) + np.asarray(scene.rack_offset_m)
    r_in = mat.outer_radius_m - mat.wall_m
    tube_mass_per_m = mat.density_kg_m3 * math.pi * (mat.outer_radius_m**2 - r_in**2)

    tubes = []
    for i, (y, length) in enumerate(zip(ys, lengths)):
        tubes.append(
            f'<body name="tube{i}" pos="0 {y:.6g} {-rack.hang_gap_m:.6g}">'
            f'<joint name="tube{i}_ball" type="ball" damping="{rack.joint_damping:.6g}"/>'
            f'<geom name="tube{i}" class="tube" type="cylinder" size="{mat.outer_radius_m:.6g} {length / 2:.6g}" '
            f'pos="0 0 {-length / 2:.6g}" mass="{tube_mass_per_m * length:.6g}"/>'
            f'<geom class="visual" type="cylinder" size="0.0015 {rack.hang_gap_m / 2:.6g}" pos="0 0 {rack.hang_gap_m / 2:.6g}" rgba="0.1 0.1 0.1 1"/>'
            "</body>"
        )
    occluders = []
    for i in scene.occluded:
        z_mid = -rack.hang_gap_m - lengths[i] / 2.0
        occluders.append(
            f'<geom name="occluder{i}" class="occluder" type="box" pos="{-OCCLUDER_STANDOFF_M:.6g} {ys[i]:.6g} {z_mid:.6g}" '
            f'size="{_v(OCCLUDER_HALF_SIZE_M)}"/>'
        )
    post_height = rack_pos[2]
    frame = (
        f'<geom name="crossbar" class="frame" type="box" size="0.012 {half_span:.6g} 0.012"/>'
        f'<geom name="post_left" class="frame" type="cylinder" fromto="0 {half_span:.6g} 0 0 {half_span:.6g} {-post_height:.6g}" size="0.012"/>'
        f'<geom name="post_right" class="frame" type="cylinder" fromto="0 {-half_span:.6g} 0 0 {-half_span:.6g} {-post_height:.6g}" size="0.012"/>'
    )
    cam_pos, cam_rotation = camera_pose(cam, scene.camera_offset_m, scene.camera_lookat_offset_m)
    x_axis, y_axis = cam_rotation[:, 0], cam_rotation[:, 1]
    light_pos = np.array([0.1, 0.3, 1.8]) + np.asarray(scene.light_offset_m)
    light_dir = np.asarray(rack.position_m) - light_pos
    intensity = scene.light_intensity
    actuators = "".join(
        f'<position name="{arm}_j{j + 1}" joint="{arm}_j{j + 1}" kp="{config.arms.kp:.6g}" '
        f'dampratio="{config.arms.damping_ratio:.6g}" ctrlrange="{math.radians(JOINT_RANGES_DEG[j][0]):.6g} {math.radians(JOINT_RANGES_DEG[j][1]):.6g}"/>'
        for arm in ARMS
        for j in range(JOINTS_PER_ARM)
    )
    return f"""<mujoco model="chime_world">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="{config.physics.timestep_s:.6g}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual><quality offsamples="0" shadowsize="256"/><global offwidth="{max(cam.width, 640)}" offheight="{max(cam.height, 480)}"/>
    <headlight ambient="{0.25 * intensity:.4g} {0.25 * intensity:.4g} {0.25 * intensity:.4g}" diffuse="{0.3 * intensity:.4g} {0.3 * intensity:.4g} {0.3 * intensity:.4g}"/></visual>
  <asset><texture type="skybox" builtin="gradient" rgb1="0.55 0.6 0.68" rgb2="0.15 0.15 0.18" width="64" height="64"/></asset>
  <default>
    <joint damping="2" armature="0.02"/>
    <geom contype="0" conaffinity="0"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="1"/></default>
    <default class="mallet"><geom contype="1" conaffinity="6" condim="3" solref="{_v(config.arms.tip_solref)}" rgba="0.15 0.15 0.15 1"/></default>
    <default class="tube"><geom contype="2" conaffinity="3" condim="3" solref="0.005 1" rgba="0.78 0.8 0.85 1"/></default>
    <default class="frame"><geom contype="4" conaffinity="1" condim="3" rgba="0.45 0.3 0.18 1"/></default>
    <default class="occluder"><geom contype="4" conaffinity="1" condim="3" rgba="0.2 0.25 0.3 1"/></default>
  </default>
  <worldbody>
    <geom name="floor" class="visual" type="plane" size="2 2 0.1" rgba="0.55 0.55 0.5 1"/>
    <geom name="table" class="visual" type="box" pos="0 0 {config.arms.base_height_m / 2 - 0.03:.6g}" size="0.12 0.3 {config.arms.base_height_m / 2 - 0.03:.6g}" rgba="0.35 0.35 0.38 1"/>
    <light name="key" pos="{_v(light_pos)}" dir="{_v(light_dir)}" diffuse="{intensity:.4g} {intensity:.4g} {intensity:.4g}" castshadow="false"/>
    <camera name="ego" pos="{_v(cam_pos)}" xyaxes="{_v(x_axis)} {_v(y_axis)}" fovy="{cam.fovy_deg:.6g}"/>
    <body name="rack" pos="{_v(rack_pos)}" euler="0 0 {scene.rack_yaw_deg:.6g}">
      {frame}
      {"".join(tubes)}
      {"".join(occluders)}
    </body>
    {_arm_xml(config, "left")}
    {_arm_xml(config, "right")}{"".join(d.mjcf(i) for i, d in enumerate(distractors))}
  </worldbody>
  <actuator>{actuators}</actuator>
  <sensor>{"".join(f'<touch name="{arm}_touch" site="{arm}_head_touch"/>' for arm in ARMS)}</sensor>
</mujoco>
"""
