"""Modal synthesis of the session audio from the contact events.

Each strike (or tube-tube clink) excites the struck tube's free-free partials with amplitude
∝ impulse, weighted by the mode shapes at the contact point and a spectral tilt that brightens
with impulse; partial n decays with tau_1 / ratio_n ** decay_exponent. A muting contact damps
everything the tube was ringing with. Residual vibrations ring from before t = 0. Room noise and
servo hum are added. Output is mono float32 in [-1, 1] at `SoundConfig`'s sample rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.sim.acoustics import mode_shape
from pipeline.sim.config import SoundConfig
from pipeline.sim.contacts import ContactEvent
from pipeline.sim.scene import Vibration

ATTACK_S = 0.0015
BRIGHT_IMPULSE_NS = 0.03  # impulse at which the spectral tilt is brightest
RESIDUAL_AMPLITUDE_PER_DEG = 0.05


@dataclass(frozen=True)
class Excitation:
    """One mallet strike as the synthesiser sees it: tube, time (s), amplitude and the contact's share of the
    tube's length."""

    tube: int
    t_s: float
    amplitude: float
    contact_fraction: float
    impulse_ns: float


def excitations_from_events(events: list[ContactEvent], gain_per_ns: float) -> list[Excitation]:
    """Strikes excite their tube; tube-tube contacts excite both tubes; mutes excite nothing."""
    out: list[Excitation] = []
    for e in events:
        if e.kind == "strike":
            out.append(Excitation(e.tube, e.t_start_s, gain_per_ns * e.impulse_ns, e.contact_fraction, e.impulse_ns))
        elif e.kind == "tube_tube":
            for tube in (e.tube, e.other):
                out.append(Excitation(tube, e.t_start_s, gain_per_ns * e.impulse_ns, e.contact_fraction, e.impulse_ns))
    return out


def mute_times(events: list[ContactEvent]) -> dict[int, list[float]]:
    """Per tube, the times (s) at which a contact starts damping it."""
    out: dict[int, list[float]] = {}
    for e in events:
        if e.kind == "mute":
            out.setdefault(e.tube, []).append(e.t_start_s)
        elif e.kind == "strike" and e.muted:
            out.setdefault(e.tube, []).append(e.t_start_s + 0.1)
    return out


def partial_amplitudes(excitation: Excitation, config: SoundConfig) -> np.ndarray:
    """Amplitude of each partial (n_partials,) for one excitation."""
    ratios = np.asarray(config.partial_ratios)
    shape = np.array([abs(float(mode_shape(k, excitation.contact_fraction))) / 2.0 for k in range(len(ratios))])
    tilt = 1.6 - 0.5 * min(1.0, excitation.impulse_ns / BRIGHT_IMPULSE_NS)
    return excitation.amplitude * shape * ratios ** (-tilt)


def synthesize(
    events: list[ContactEvent],
    tube_frequencies_hz: np.ndarray,
    residual: tuple[Vibration, ...],
    duration_s: float,
    config: SoundConfig,
    sample_rate: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """Session audio (n_samples,) float32 covering [0, duration_s + tail_s)."""
    n = int(round((duration_s + config.tail_s) * sample_rate))
    t = np.arange(n) / sample_rate
    ratios = np.asarray(config.partial_ratios)
    decays = config.fundamental_decay_s / ratios**config.decay_exponent
    excitations = excitations_from_events(events, config.gain_per_ns)
    for vib in residual:  # ringing left over from an earlier strike, struck 0.5..1.5 s before t = 0
        excitations.append(Excitation(vib.tube, -float(rng.uniform(0.5, 1.5)), RESIDUAL_AMPLITUDE_PER_DEG * vib.amplitude_deg, 0.5, 0.01))
    mutes = mute_times(events)
    signal = np.zeros(n)
    for ex in excitations:
        start = max(0, int(np.ceil(ex.t_s * sample_rate)))
        if start >= n:
            continue
        local = t[start:] - ex.t_s
        envelope = np.minimum(1.0, local / ATTACK_S)
        for m in mutes.get(ex.tube, []):
            if m > ex.t_s:
                envelope = envelope * np.exp(-np.maximum(0.0, t[start:] - m) / config.mute_decay_s)
        phases = rng.uniform(0, 2 * np.pi, len(ratios)) if ex.t_s < 0 else np.zeros(len(ratios))
        for amp, ratio, tau, phase in zip(partial_amplitudes(ex, config), ratios, decays, phases):
            f = tube_frequencies_hz[ex.tube] * ratio
            if f >= sample_rate / 2:
                continue
            signal[start:] += amp * envelope * np.exp(-local / tau) * np.sin(2 * np.pi * f * local + phase)
        if ex.t_s >= 0:  # felt-on-metal thump: a 3 ms noise burst
            burst = min(n - start, int(0.003 * sample_rate))
            signal[start : start + burst] += 0.1 * ex.amplitude * rng.standard_normal(burst) * np.hanning(burst)
    noise = rng.standard_normal(n) * config.noise_rms
    hum = sum(np.sin(2 * np.pi * 120.0 * h * t) / h for h in (1, 2, 3)) * config.hum_rms
    return np.clip(signal + noise + hum, -1.0, 1.0).astype(np.float32)
