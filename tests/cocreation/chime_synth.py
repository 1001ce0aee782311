"""An independent tubular-chime synthesizer for the hearing tests: not the simulator's model.

Where `pipeline.sim.audio` adds decaying sinusoids in phase at the strike time plus a noise
burst, this one drives each mode of the tube as a damped oscillator with the strike's *force
pulse* (a half-sine of 0.4-1.6 ms, shorter when harder, so a hard strike is brighter), takes the
radiated sound as the modes' velocity, splits every mode into two polarisations a fraction of a
hertz apart (they beat), gives each tube its own small inharmonicity, decays each mode with its
own randomly perturbed time, and plays the result in a small room (an exponentially decaying
noise reverberation) with pink-ish background noise. A strike on a ringing tube adds the new
force to the modes' motion, so it meets the old vibration at whatever phase the timing gives.

`chime_rack` gives the instrument as a listener would measure it (fundamentals and mean partial
ratios); `render` the audio of a list of strikes (time s, tube index, velocity 0..1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.fft import next_fast_len

BEAM_ROOTS = np.array([4.7300, 7.8532, 10.9956, 14.1372, 17.2788])  # free-free Euler-Bernoulli beam, beta_n L
SAMPLE_RATE = 22050


@dataclass(frozen=True)
class ChimeRack:
    fundamentals_hz: np.ndarray  # (tubes,)
    ratios: np.ndarray  # (tubes, modes): each tube's own partial ratios
    decays_s: np.ndarray  # (tubes, modes)
    split_hz: np.ndarray  # (tubes, modes): polarisation splitting

    @property
    def mean_ratios(self) -> tuple[float, ...]:
        return tuple(float(r) for r in self.ratios.mean(axis=0))


def chime_rack(fundamentals_hz, rng: np.random.Generator) -> ChimeRack:
    f0 = np.asarray(fundamentals_hz, dtype=float)
    ideal = (BEAM_ROOTS / BEAM_ROOTS[0]) ** 2 * (1 - 0.004 * np.arange(5))  # a thick wall lowers the upper modes a little
    ratios = ideal[None, :] * 2 ** (rng.uniform(-1.0, 1.0, (len(f0), 5)) / 1200)  # +-1 cent per tube and mode
    ratios[:, 0] = 1.0
    decays = 4.0 * (1.0 / ideal[None, :]) ** 0.55 * rng.uniform(0.8, 1.2, (len(f0), 5))
    return ChimeRack(f0, ratios, decays, rng.uniform(0.1, 0.6, (len(f0), 5)))


def _force_pulse(velocity: float) -> np.ndarray:
    width_s = 0.0016 - 0.0012 * velocity  # a harder strike is a shorter contact
    n = max(3, int(round(width_s * SAMPLE_RATE)))
    return np.sin(np.pi * (np.arange(n) + 0.5) / n) * velocity


def render(strikes, rack: ChimeRack, duration_s: float, rng: np.random.Generator, noise_db: float = -62.0) -> np.ndarray:
    """(n,) float32 audio of `strikes` [(time s, tube, velocity)] on `rack`, in a small room."""
    n = int(duration_s * SAMPLE_RATE)
    t = np.arange(n) / SAMPLE_RATE
    force = {tube: np.zeros(n) for tube in {s[1] for s in strikes}}
    for time_s, tube, velocity in strikes:
        pulse = _force_pulse(velocity)
        k = int(round(time_s * SAMPLE_RATE))
        force[tube][k : k + len(pulse)] += pulse[: n - k]
    size = next_fast_len(2 * n)  # linear, not circular, convolution
    out = np.zeros(n)
    position = rng.uniform(0.2, 0.3)  # where the mallet meets the tube (fraction of its length)
    for tube, f in force.items():
        response = np.zeros(n)  # the tube's radiated velocity for a unit impulse: its modes, each in two polarisations
        for m in range(5):
            freq = rack.fundamentals_hz[tube] * rack.ratios[tube, m]
            if freq > SAMPLE_RATE / 2 - 500:
                continue
            shape = abs(np.cos(np.pi * (m + 1.5) * position))  # an approximate free-free mode shape at the strike point
            for split in (-0.5, 0.5):
                w = 2 * np.pi * (freq + split * rack.split_hz[tube, m])
                response += shape * 0.5 * np.exp(-t / rack.decays_s[tube, m]) * np.cos(w * t)
        out += np.fft.irfft(np.fft.rfft(f, size) * np.fft.rfft(response, size), size)[:n]
    ir_t = np.arange(int(0.4 * SAMPLE_RATE)) / SAMPLE_RATE
    room = rng.standard_normal(len(ir_t)) * np.exp(-ir_t / 0.06) * 0.02
    room[0] = 1.0
    size = next_fast_len(n + len(room))
    out = np.fft.irfft(np.fft.rfft(out, size) * np.fft.rfft(room, size), size)[:n]
    out /= np.max(np.abs(out)) + 1e-12
    noise = np.cumsum(rng.standard_normal(n)) * 0.02
    noise = (noise - np.convolve(noise, np.ones(64) / 64, mode="same")) + rng.standard_normal(n)  # pink-ish, no drift
    out += noise / np.std(noise) * 10 ** (noise_db / 20)
    return (0.5 * out).astype(np.float32)
