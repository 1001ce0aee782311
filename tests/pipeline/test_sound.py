import numpy as np

from pipeline.sim.audio import synthesize
from pipeline.sim.config import SoundConfig
from pipeline.sim.contacts import ContactEvent

RATE = 22050
FREQS = np.array([261.6, 293.7, 329.6, 349.2, 392.0, 440.0, 493.9])


def strike(tube, t, impulse=0.02, fraction=0.5, kind="strike", muted=False):
    return ContactEvent(kind, "left", tube, -1, t, t + 0.004, impulse, (0.0, 0.0, 0.0), fraction, 0.6, muted)


def spectrum_peak_hz(audio, start_s, end_s):
    seg = audio[int(start_s * RATE) : int(end_s * RATE)]
    spec = np.abs(np.fft.rfft(seg * np.hanning(len(seg))))
    freqs = np.fft.rfftfreq(len(seg), 1 / RATE)
    band = freqs > 150
    return freqs[band][spec[band].argmax()]


def rms(audio, start_s, end_s):
    return float(np.sqrt(np.mean(audio[int(start_s * RATE) : int(end_s * RATE)] ** 2)))


def test_the_strongest_partial_is_the_struck_tubes_fundamental():
    config = SoundConfig()
    for tube in range(7):
        for fraction in (0.3, 0.5, 0.72):
            audio = synthesize([strike(tube, 0.1, fraction=fraction)], FREQS, (), 1.0, config, RATE, np.random.default_rng(0))
            assert abs(spectrum_peak_hz(audio, 0.15, 1.0) - FREQS[tube]) < 3.0, (tube, fraction)


def test_a_weak_strike_is_quiet_and_a_wrong_tube_sounds_wrong():
    config = SoundConfig()
    loud = synthesize([strike(3, 0.1, impulse=0.03)], FREQS, (), 1.0, config, RATE, np.random.default_rng(0))
    soft = synthesize([strike(3, 0.1, impulse=0.006)], FREQS, (), 1.0, config, RATE, np.random.default_rng(0))
    assert rms(loud, 0.1, 0.6) > 3 * rms(soft, 0.1, 0.6)
    other = synthesize([strike(5, 0.1)], FREQS, (), 1.0, config, RATE, np.random.default_rng(0))
    assert abs(spectrum_peak_hz(other, 0.15, 1.0) - FREQS[3]) > 50


def test_a_muted_tube_stops_ringing():
    config = SoundConfig()
    rings = synthesize([strike(2, 0.1)], FREQS, (), 1.5, config, RATE, np.random.default_rng(0))
    muted = synthesize([strike(2, 0.1), strike(2, 0.5, kind="mute", impulse=0.01)], FREQS, (), 1.5, config, RATE, np.random.default_rng(0))
    assert rms(muted, 0.1, 0.45) == rms(rings, 0.1, 0.45)
    assert rms(muted, 0.8, 1.4) < 0.1 * rms(rings, 0.8, 1.4)
    assert rms(muted, 0.8, 1.4) < 3 * config.noise_rms  # down to the room noise


def test_silence_is_just_room_noise():
    config = SoundConfig()
    audio = synthesize([], FREQS, (), 1.0, config, RATE, np.random.default_rng(0))
    assert len(audio) == int((1.0 + config.tail_s) * RATE) and audio.dtype == np.float32
    assert rms(audio, 0, 2.0) < 3 * config.noise_rms
