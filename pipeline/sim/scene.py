"""Per-episode scene parameters, drawn from one seeded RNG and recorded in full."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from pipeline.music.pitch import note_to_hz
from pipeline.sim.acoustics import tube_length_m
from pipeline.sim.config import LayoutConfig, RackConfig, RandomizationConfig
from pipeline.sim.layouts import RackLayout, sample_layout


@dataclass(frozen=True)
class Vibration:
    """Residual swing of one tube at t = 0: amplitude (deg) in a vertical plane at `azimuth_deg`."""

    tube: int
    amplitude_deg: float
    azimuth_deg: float
    phase_rad: float


@dataclass(frozen=True)
class Scene:
    """Everything randomised in one episode. Offsets are relative to the configured nominal poses."""

    rack_offset_m: tuple[float, float, float]
    rack_yaw_deg: float
    light_intensity: float
    light_offset_m: tuple[float, float, float]
    camera_offset_m: tuple[float, float, float]
    camera_lookat_offset_m: tuple[float, float, float]
    occluded: tuple[int, ...]
    vibrating: tuple[Vibration, ...]
    detune_cents: tuple[float, ...]  # per tube, actual pitch vs the nominal note
    layout: RackLayout | None = None  # the rack this scene is played on; None = the configured `world.rack`

    def to_dict(self) -> dict:
        """The scene as JSON values (its layout included)."""
        data = asdict(self)
        data["layout"] = None if self.layout is None else self.layout.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: dict) -> Scene:
        """The scene `to_dict` wrote."""
        fields = dict(data)
        fields["vibrating"] = tuple(Vibration(**v) for v in fields["vibrating"])
        for key in ("rack_offset_m", "light_offset_m", "camera_offset_m", "camera_lookat_offset_m", "occluded", "detune_cents"):
            fields[key] = tuple(fields[key])
        layout = fields.get("layout")  # absent in records written before layouts existed
        fields["layout"] = None if layout is None else RackLayout.from_dict(layout)
        return cls(**fields)

    @classmethod
    def nominal(cls, n_tubes: int) -> Scene:
        """No randomisation: the rack at its nominal pose, nothing occluded or swinging, in tune."""
        return cls((0.0, 0.0, 0.0), 0.0, 0.7, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (), (), (0.0,) * n_tubes)

    @property
    def vibrating_tubes(self) -> tuple[int, ...]:
        """Indices of the tubes still ringing when the episode starts."""
        return tuple(v.tube for v in self.vibrating)


def scene_rack(rack: RackConfig, scene: Scene) -> RackConfig:
    """The rack `scene` is played on: its layout applied to `rack`, or `rack` itself."""
    return rack if scene.layout is None else scene.layout.applied_to(rack)


def tube_frequencies_hz(rack: RackConfig, scene: Scene) -> np.ndarray:
    """Actual fundamentals (Hz) of the tubes of `scene_rack(rack, scene)`, including the scene's detuning. Shape (N,)."""
    rack = scene_rack(rack, scene)
    nominal = np.array([note_to_hz(n) for n in rack.notes])
    return nominal * 2.0 ** (np.asarray(scene.detune_cents) / 1200.0)


def tube_lengths_m(rack: RackConfig, scene: Scene) -> np.ndarray:
    """Tube lengths (m) from the bar law for the actual frequencies of `scene_rack(rack, scene)`. Shape (N,)."""
    return np.array([tube_length_m(f, rack.material) for f in tube_frequencies_hz(rack, scene)])


def sample_scene(
    rack: RackConfig, rnd: RandomizationConfig, detune_cents_max: float, rng: np.random.Generator, layouts: LayoutConfig | None = None
) -> Scene:
    """Draw one scene. Every random quantity comes from `rng`, in a fixed order: the rack layout
    first when `layouts` is enabled (else none is drawn and the scene keeps `rack`), then the rest."""
    layout = sample_layout(layouts, rng) if layouts is not None and layouts.enabled else None
    n = len(rack.notes) if layout is None else len(layout.notes)

    def sym(scale: float, size: int | None = None):
        return rng.uniform(-scale, scale, size)

    rack_offset = (float(sym(rnd.rack_xy_m)), float(sym(rnd.rack_xy_m)), float(sym(rnd.rack_z_m)))
    rack_yaw = float(sym(rnd.rack_yaw_deg))
    light_intensity = float(rng.uniform(*rnd.light_intensity))
    light_offset = tuple(float(v) for v in sym(rnd.light_offset_m, 3))
    camera_offset = tuple(float(v) for v in sym(rnd.camera_position_m, 3))
    lookat_offset = tuple(float(v) for v in sym(rnd.camera_lookat_m, 3))
    occluded_mask = rng.random(n) < rnd.p_occluded
    occluded = [int(i) for i in np.flatnonzero(occluded_mask)]
    rng.shuffle(occluded)
    occluded = tuple(sorted(occluded[: rnd.max_occluded]))
    vib_mask = rng.random(n) < rnd.p_vibrating
    vib_amp = rng.uniform(*rnd.vibration_deg, n)
    vib_az = rng.uniform(0.0, 180.0, n)
    vib_phase = rng.uniform(0.0, 2 * np.pi, n)
    vibrating = tuple(Vibration(int(i), float(vib_amp[i]), float(vib_az[i]), float(vib_phase[i])) for i in np.flatnonzero(vib_mask))
    detune = tuple(float(v) for v in sym(detune_cents_max, n))
    return Scene(rack_offset, rack_yaw, light_intensity, light_offset, camera_offset, lookat_offset, occluded, vibrating, detune, layout)
