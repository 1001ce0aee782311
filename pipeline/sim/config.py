"""Typed configuration of the chime world. Lengths in metres, angles in degrees, times in seconds."""

from __future__ import annotations

from dataclasses import dataclass, field

from pipeline.music.pitch import note_to_midi

DIATONIC7 = ("C4", "D4", "E4", "F4", "G4", "A4", "B4")
PENTATONIC5 = ("C4", "D4", "E4", "G4", "A4")
MAX_TUBES = 8  # fixed slot count of the constraint vector


@dataclass(frozen=True)
class TubeMaterial:
    """Thin-walled tube; defaults are aluminium 6061."""

    outer_radius_m: float = 0.008
    wall_m: float = 0.0012
    youngs_modulus_pa: float = 69e9
    density_kg_m3: float = 2700.0

    def __post_init__(self) -> None:
        if not 0 < self.wall_m < self.outer_radius_m:
            raise ValueError(f"wall_m must be in (0, outer_radius_m={self.outer_radius_m}), got {self.wall_m}")


@dataclass(frozen=True)
class RackConfig:
    """Chime rack: tubes hung from a crossbar on damped ball joints, centred at `position_m`."""

    notes: tuple[str, ...] = DIATONIC7
    material: TubeMaterial = field(default_factory=TubeMaterial)
    spacing_m: float = 0.065
    position_m: tuple[float, float, float] = (0.43, 0.0, 1.0)  # crossbar centre (x, y, z)
    hang_gap_m: float = 0.02  # crossbar to the ball joint / tube top
    joint_damping: float = 0.015  # N·m·s/rad on each ball joint
    frame_post_offset_m: float = 0.06  # posts stand this far beyond the outer tubes

    def __post_init__(self) -> None:
        if not 2 <= len(self.notes) <= MAX_TUBES:
            raise ValueError(f"notes: expected 2..{MAX_TUBES} tubes, got {len(self.notes)}")
        midis = [note_to_midi(n) for n in self.notes]
        if midis != sorted(midis) or len(set(midis)) != len(midis):
            raise ValueError(f"notes: expected strictly ascending pitches, got {list(self.notes)}")
        if self.spacing_m <= 2 * self.material.outer_radius_m:
            raise ValueError(f"spacing_m={self.spacing_m} leaves no gap between tubes of radius {self.material.outer_radius_m}")


@dataclass(frozen=True)
class RecoilConfig:
    """The arm controller's strike reflex (below the action interface: the expert and every policy
    execute through it; `pipeline.sim.recoil`). When the mallet head's touch sensor reads more
    than `trigger_n` (N) while the arm moves faster than `min_speed_rad_s` (joint-space norm), a
    wall goes up in joint space `back_off_s` (s) of the arm's own motion behind the pose of the
    touch, perpendicular to that motion: the actuators get the command with any part beyond the
    wall removed (the arm recoils at once and still follows the command along the wall), and the
    wall vanishes once the command itself is behind it. Proprioception only (touch sensor, joint
    state), never the scene. It is what lets a strike forgive depth error: the drive can be
    planned well past the contact point (`teleop.overshoot_m`) because the arm rebounds wherever it
    meets the tube. `enabled: false` gives the bare position servo."""

    enabled: bool = True
    trigger_n: float = 0.2
    back_off_s: float = 0.04
    min_speed_rad_s: float = 0.05

    def __post_init__(self) -> None:
        if self.trigger_n <= 0 or self.back_off_s <= 0 or self.min_speed_rad_s < 0:
            raise ValueError(f"recoil: trigger_n and back_off_s must be > 0 and min_speed_rad_s >= 0, got {self}")


@dataclass(frozen=True)
class ArmConfig:
    """Two identical 6-DoF arms on a pedestal, left at +y, right at -y."""

    base_height_m: float = 0.42
    base_separation_m: float = 0.40
    upper_arm_m: float = 0.30
    forearm_m: float = 0.28
    handle_m: float = 0.13
    tip_radius_m: float = 0.016
    kp: float = 2000.0  # position-actuator stiffness, N·m/rad
    damping_ratio: float = 1.0
    tip_mass_kg: float = 0.025  # mallet head, on a sprung slide joint along the handle
    tip_stiffness_n_m: float = 150.0
    tip_damping_ns_m: float = 0.4
    tip_travel_m: float = 0.015  # ± slide range of the head
    tip_solref: tuple[float, float] = (0.004, 1.0)  # soft contact of the felt head (time constant s, damping ratio)
    recoil: RecoilConfig = field(default_factory=RecoilConfig)


@dataclass(frozen=True)
class CameraConfig:
    """Egocentric RGB camera between the arms, looking at the rack."""

    width: int = 128
    height: int = 128
    fovy_deg: float = 58.0
    position_m: tuple[float, float, float] = (-0.22, 0.0, 1.02)
    lookat_m: tuple[float, float, float] = (0.43, 0.0, 0.66)

    def __post_init__(self) -> None:
        if self.width < 16 or self.height < 16:
            raise ValueError(f"camera size must be at least 16x16, got {self.width}x{self.height}")


@dataclass(frozen=True)
class PhysicsConfig:
    """The simulation clock: MuJoCo timestep (s), control rate (Hz) and audio sample rate (Hz)."""

    timestep_s: float = 0.002
    control_hz: float = 20.0
    audio_rate_hz: int = 22050

    def __post_init__(self) -> None:
        steps = 1.0 / (self.control_hz * self.timestep_s)
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise ValueError(f"1/(control_hz*timestep_s) must be a whole number of physics steps, got {steps}")

    @property
    def substeps(self) -> int:
        """MuJoCo steps per control tick."""
        return round(1.0 / (self.control_hz * self.timestep_s))


@dataclass(frozen=True)
class SoundConfig:
    """Modal synthesis of struck tubes plus room noise."""

    partial_ratios: tuple[float, ...] = (1.0, 2.757, 5.404, 8.933, 13.344)
    fundamental_decay_s: float = 3.0
    decay_exponent: float = 0.7  # tau_n = tau_1 / ratio_n ** exponent
    detune_cents_max: float = 6.0  # per-tube tuning error drawn per rack, uniform in ±max
    gain_per_ns: float = 12.0  # partial amplitude scale per N·s of impulse
    mute_decay_s: float = 0.04
    noise_rms: float = 0.002  # room noise, full scale = 1
    hum_rms: float = 0.001  # servo hum, 120 Hz and harmonics
    tail_s: float = 1.0  # audio rendered past the last control step


@dataclass(frozen=True)
class ContactConfig:
    """Strike detection thresholds."""

    debounce_s: float = 0.02  # contacts of one pair closer than this merge into one event
    strike_speed_min_mps: float = 0.05  # mallet approach speed separating strikes from muting contacts
    max_dwell_s: float = 0.015  # a strike touching longer than this is a push: it damps (mutes) the tube. The expert's
    # clean strikes touch for <= 6 ms (99th percentile; 18 ms once in 500 demonstrations); experiment E-029 (docs/experiments.md)
    audible_impulse_ns: tuple[float, float] = (0.004, 0.25)  # audible, undistorted strike band (N·s)


@dataclass(frozen=True)
class RandomizationConfig:
    """Per-episode scene randomisation ranges (all uniform unless stated)."""

    rack_xy_m: float = 0.025  # ± shift of the rack in x and y
    rack_z_m: float = 0.02
    rack_yaw_deg: float = 8.0
    light_intensity: tuple[float, float] = (0.5, 0.9)
    light_offset_m: float = 0.3
    camera_position_m: float = 0.008
    camera_lookat_m: float = 0.015
    p_occluded: float = 0.12  # per tube
    max_occluded: int = 2
    p_vibrating: float = 0.2  # per tube
    vibration_deg: tuple[float, float] = (0.4, 1.5)  # residual swing amplitude


@dataclass(frozen=True)
class LayoutConfig:
    """Per-scene rack layouts (`pipeline.sim.layouts`; off by default: every scene keeps `rack`).
    A drawn layout is a contiguous run of `pitch_pool` with a count from `tube_counts` and a
    spacing uniform in `spacing_m` (low, high), metres."""

    enabled: bool = False
    tube_counts: tuple[int, ...] = (4, 6, 7, 8)
    pitch_pool: tuple[str, ...] = ("C4", "D4", "E4", "F4", "G4", "A4", "B4", "C5")
    spacing_m: tuple[float, float] = (0.055, 0.075)

    def __post_init__(self) -> None:
        if not self.tube_counts or any(not 2 <= n <= min(MAX_TUBES, len(self.pitch_pool)) for n in self.tube_counts):
            raise ValueError(
                f"layouts.tube_counts: expected counts in 2..{min(MAX_TUBES, len(self.pitch_pool))} "
                f"(MAX_TUBES and the pitch pool's size), got {list(self.tube_counts)}"
            )
        midis = [note_to_midi(n) for n in self.pitch_pool]
        if midis != sorted(midis) or len(set(midis)) != len(midis):
            raise ValueError(f"layouts.pitch_pool: expected strictly ascending pitches, got {list(self.pitch_pool)}")
        low, high = self.spacing_m
        if not 0 < low <= high:
            raise ValueError(f"layouts.spacing_m: expected 0 < low <= high (m), got {list(self.spacing_m)}")
        RackConfig(notes=tuple(self.pitch_pool[: min(self.tube_counts)]), spacing_m=low)  # the tightest rack must fit


@dataclass(frozen=True)
class WorldConfig:
    """Everything the world is built from: rack, arms, camera, physics, sound, contacts, randomisation
    and rack layouts."""

    rack: RackConfig = field(default_factory=RackConfig)
    arms: ArmConfig = field(default_factory=ArmConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    sound: SoundConfig = field(default_factory=SoundConfig)
    contacts: ContactConfig = field(default_factory=ContactConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)
    layouts: LayoutConfig = field(default_factory=LayoutConfig)
