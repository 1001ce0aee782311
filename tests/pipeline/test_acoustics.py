import numpy as np
import pytest

from pipeline.music.pitch import note_to_hz, note_to_midi
from pipeline.sim.acoustics import fundamental_hz, mode_shape, partial_ratios, tube_length_m
from pipeline.sim.config import DIATONIC7, RackConfig, TubeMaterial
from pipeline.sim.scene import Scene, tube_frequencies_hz, tube_lengths_m


def test_partial_ratios_are_the_free_free_series():
    np.testing.assert_allclose(partial_ratios(5), [1.0, 2.757, 5.404, 8.933, 13.344], atol=2e-3)


def test_length_and_frequency_are_inverse_and_obey_the_bar_law():
    material = TubeMaterial()
    lengths = np.array([tube_length_m(note_to_hz(n), material) for n in DIATONIC7])
    freqs = np.array([fundamental_hz(length, material) for length in lengths])
    np.testing.assert_allclose(freqs, [note_to_hz(n) for n in DIATONIC7], rtol=1e-12)
    # f ∝ 1/L^2: f * L^2 is the same constant for every tube
    product = freqs * lengths**2
    np.testing.assert_allclose(product, product[0], rtol=1e-12)
    # an octave up is a tube 1/sqrt(2) as long
    assert tube_length_m(2 * 261.63, material) == pytest.approx(tube_length_m(261.63, material) / np.sqrt(2))
    assert np.all(np.diff(lengths) < 0), "higher notes must be shorter"


def test_scene_detuning_shifts_frequency_and_length_consistently():
    rack = RackConfig()
    scene = Scene.nominal(7)
    detuned = Scene(**{**scene.__dict__, "detune_cents": (12.0, 0, 0, 0, 0, 0, -12.0)})
    f0, f1 = tube_frequencies_hz(rack, scene), tube_frequencies_hz(rack, detuned)
    assert f1[0] / f0[0] == pytest.approx(2 ** (12 / 1200))
    l0, l1 = tube_lengths_m(rack, scene), tube_lengths_m(rack, detuned)
    assert (l0[0] / l1[0]) ** 2 == pytest.approx(f1[0] / f0[0])


def test_mode_shape_has_the_fundamental_node_and_centre_antinode():
    assert abs(float(mode_shape(0, 0.2242))) < 1e-3
    assert abs(float(mode_shape(1, 0.5))) < 1e-6  # mode 2 is antisymmetric
    assert abs(float(mode_shape(0, 0.0))) == pytest.approx(2.0)


def test_pitch_names():
    assert note_to_midi("C4") == 60 and note_to_midi("A4") == 69 and note_to_midi("Bb3") == 58
    assert note_to_hz("A4") == pytest.approx(440.0)
    with pytest.raises(ValueError, match="H4"):
        note_to_midi("H4")
