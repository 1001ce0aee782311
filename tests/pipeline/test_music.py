import json

import numpy as np
import pytest
import soundfile as sf

from copolicy.cli import main
from pipeline.music.instrument import Instrument
from pipeline.music.pitch import note_to_hz
from pipeline.music.transcribe import quantize, transcribe
from pipeline.music.tuning import adjacent_frequency, tuning_accuracy
from pipeline.sim.audio import synthesize
from pipeline.sim.config import DIATONIC7, SoundConfig
from pipeline.sim.contacts import ContactEvent

RACK = tuple(note_to_hz(n) for n in DIATONIC7)
F4, G4, E4, B4, A4 = (note_to_hz(n) for n in ("F4", "G4", "E4", "B4", "A4"))


def test_tuning_accuracy_worked_numbers():
    assert tuning_accuracy(F4, F4, RACK) == 1.0
    # 350 Hz against F4 = 349.228 Hz: F_n is G4 = 391.995 Hz; 1 - 0.772/41.995 = 0.98162
    assert tuning_accuracy(350.0, F4, RACK) == pytest.approx(1 - (350.0 - F4) / (G4 - 350.0), abs=1e-12)
    assert tuning_accuracy(350.0, F4, RACK) == pytest.approx(0.98162, abs=1e-5)
    # 370 Hz: 1 - 20.772/21.995 = 0.0556
    assert tuning_accuracy(370.0, F4, RACK) == pytest.approx(0.05563, abs=1e-4)
    # below the target the neighbour is E4 = 329.628 Hz; 340 Hz: 1 - 9.228/10.372 = 0.1103
    assert adjacent_frequency(F4, 340.0, RACK) == pytest.approx(E4)
    assert tuning_accuracy(340.0, F4, RACK) == pytest.approx(1 - (F4 - 340.0) / (340.0 - E4), abs=1e-12)
    # past the midpoint and beyond the neighbour the clip holds it at 0
    assert tuning_accuracy(380.0, F4, RACK) == 0.0 and tuning_accuracy(G4, F4, RACK) == 0.0 and tuning_accuracy(420.0, F4, RACK) == 0.0
    assert tuning_accuracy(None, F4, RACK) == 0.0 and tuning_accuracy(float("nan"), F4, RACK) == 0.0


def test_tuning_accuracy_at_the_instrument_edge_mirrors_the_step():
    above = adjacent_frequency(B4, 500.0, RACK)  # no note above B4: mirror A4 -> B4
    assert above == pytest.approx(B4 * B4 / A4)
    assert 0.0 < tuning_accuracy(495.0, B4, RACK) < 1.0


def _session(tubes, onsets, freqs, rng, impulses=None):
    events = [
        ContactEvent(
            "strike", "left", int(k), -1, t, t + 0.004, 0.02 if impulses is None else impulses[i], (0.0, 0.0, 0.0), 0.5, 0.6, False
        )
        for i, (k, t) in enumerate(zip(tubes, onsets))
    ]
    return synthesize(events, np.asarray(freqs), (), onsets[-1] + 0.6, SoundConfig(), 22050, rng)


def test_transcribes_an_eight_note_sequence_with_ringing_overlap():
    rng = np.random.default_rng(3)
    detune = rng.uniform(-6, 6, 7)
    freqs = np.array(RACK) * 2 ** (detune / 1200)
    tubes = [0, 2, 4, 5, 4, 2, 1, 6]  # G4 and E4 are struck again while still ringing
    onsets = [0.3 + 0.5 * i for i in range(8)]
    audio = _session(tubes, onsets, freqs, rng)
    notes = transcribe(audio, 22050, 120.0, Instrument(DIATONIC7, tuple(freqs)), t0_s=onsets[0])
    assert len(notes) >= 7  # a re-strike of a ringing tube can be missed (documented weak case)
    for n in notes:
        i = int(np.argmin([abs(n.onset_s - t) for t in onsets]))
        assert abs(n.onset_s - onsets[i]) < 0.05 and n.note == DIATONIC7[tubes[i]]
        assert n.onset_beats == float(i)  # 120 BPM: one beat apart, beat 0 at the first strike
        assert abs(1200 * np.log2(n.frequency_hz / freqs[tubes[i]])) < 2.0  # F_s within 2 cents
        assert tuning_accuracy(n.frequency_hz, freqs[tubes[i]], tuple(freqs)) > 0.95


def test_transcribes_distinct_notes_completely():
    rng = np.random.default_rng(8)
    tubes = [0, 4, 2, 6, 1, 5, 3]
    onsets = [0.3 + 0.5 * i for i in range(7)]
    notes = transcribe(_session(tubes, onsets, RACK, rng), 22050, 120.0, Instrument.nominal(DIATONIC7))
    assert [n.note for n in notes] == [DIATONIC7[k] for k in tubes]


def test_two_players_on_one_onset_are_both_heard_only_when_asked():
    from pipeline.music.transcribe import TranscriberConfig

    rng = np.random.default_rng(5)
    tubes, onsets = [0, 4, 2, 6], [0.3, 0.3, 1.3, 1.3]  # C4 + G4 together, then E4 + B4 together
    audio = _session(tubes, onsets, RACK, rng)
    one = transcribe(audio, 22050, 120.0, Instrument.nominal(DIATONIC7))
    two = transcribe(audio, 22050, 120.0, Instrument.nominal(DIATONIC7), TranscriberConfig(max_notes_per_onset=2))
    assert len(one) <= 2  # one note per onset by default (the striking evaluation's single-strike trials)
    assert sorted(n.note for n in two) == sorted(DIATONIC7[k] for k in tubes)


def test_a_wrong_tube_scores_zero_tuning_accuracy():
    rng = np.random.default_rng(4)
    audio = _session([4], [0.3], RACK, rng)  # G4 struck
    (note,) = transcribe(audio, 22050, 120.0, Instrument.nominal(DIATONIC7))
    assert note.note == "G4" and tuning_accuracy(note.frequency_hz, F4, RACK) == 0.0  # target was F4


def test_silence_and_noise_give_no_notes():
    rng = np.random.default_rng(5)
    noise = (rng.standard_normal(22050 * 2) * 0.01).astype(np.float32)
    assert transcribe(noise, 22050, 120.0, Instrument.nominal(DIATONIC7)) == []
    assert transcribe(np.zeros(22050, np.float32), 22050, 120.0, Instrument.nominal(DIATONIC7)) == []


def test_unknown_instrument_path_uses_yin():
    rng = np.random.default_rng(6)
    audio = _session([5], [0.3], RACK, rng, impulses=[0.03])
    (note,) = transcribe(audio, 22050, 100.0, None)
    # a generic tracker on inharmonic chime partials: right note, tens of cents off (documented)
    assert note.note == "A4" and abs(1200 * np.log2(note.frequency_hz / A4)) < 50


def test_quantize_uses_the_tempo():
    beats, durations = quantize([1.0, 1.5, 1.76, 2.5], 120.0, 4)
    assert beats == [0.0, 1.0, 1.5, 3.0] and durations == [1.0, 0.5, 1.5, 1.0]
    beats, _ = quantize([0.2, 0.8], 100.0, 4, t0_s=0.2)
    assert beats == [0.0, 1.0]


def test_transcribe_cli_prints_json(tmp_path, capsys):
    rng = np.random.default_rng(7)
    audio = _session([0, 4], [0.3, 0.8], RACK, rng)
    wav = tmp_path / "clip.wav"
    sf.write(wav, audio, 22050)
    rack = tmp_path / "rack.json"
    rack.write_text(json.dumps(Instrument.nominal(DIATONIC7).to_dict()))
    assert main(["transcribe", str(wav), "--tempo", "120", "--instrument", str(rack)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [n["note"] for n in out["notes"]] == ["C4", "G4"] and out["notes"][1]["onset_beats"] == 1.0
    restruck = tmp_path / "restruck.wav"  # G4 struck again while it rings: the default recogniser hears both
    sf.write(restruck, _session([4, 4], [0.3, 0.75], RACK, rng), 22050)
    assert main(["transcribe", str(restruck), "--tempo", "120", "--instrument", str(rack)]) == 0
    assert [n["note"] for n in json.loads(capsys.readouterr().out)["notes"]] == ["G4", "G4"]
    (tmp_path / "bad.wav").write_bytes(b"not audio")
    assert main(["transcribe", str(tmp_path / "bad.wav"), "--tempo", "120"]) == 2
    assert "bad.wav: not a readable audio file" in capsys.readouterr().err


def test_instrument_file_errors(tmp_path):
    bad = tmp_path / "rack.json"
    bad.write_text('{"fundamentals_hz": [1, 2]}')
    with pytest.raises(ValueError, match="rack.json: not an instrument description"):
        Instrument.from_json(bad)
    with pytest.raises(ValueError, match="strictly ascending"):
        Instrument(("C4", "D4"), (300.0, 200.0))


def test_the_simulators_room_noise_and_servo_hum_alone_give_no_notes():
    from pipeline.sim.audio import synthesize
    from pipeline.sim.config import SoundConfig

    freqs = np.array(Instrument.nominal(DIATONIC7).fundamentals_hz)
    for seed in range(6):
        background = synthesize([], freqs, (), 2.0, SoundConfig(), 22050, np.random.default_rng(seed))
        assert transcribe(background, 22050, 120.0, Instrument.nominal(DIATONIC7)) == [], seed


def test_the_strike_recogniser_hears_a_re_strike_at_any_phase_of_the_ringing():
    from pipeline.music.strike_hearing import hear_strikes

    rng = np.random.default_rng(9)
    for gap_s in np.linspace(0.3, 0.9, 13):  # the second strike meets the first's vibration at 13 phases
        audio = _session([4, 4], [0.3, 0.3 + float(gap_s)], RACK, rng)
        notes = hear_strikes(audio, 22050, 120.0, Instrument.nominal(DIATONIC7))
        assert [n.note for n in notes] == ["G4", "G4"], gap_s
        assert abs(notes[1].onset_s - (0.3 + gap_s)) < 0.01  # the onset sits at the attack


def test_the_strike_recogniser_hears_nothing_in_noise_and_hum():
    from pipeline.music.strike_hearing import hear_strikes

    freqs = np.array(Instrument.nominal(DIATONIC7).fundamentals_hz)
    for seed in range(4):
        background = synthesize([], freqs, (), 2.0, SoundConfig(), 22050, np.random.default_rng(seed))
        noise = (np.random.default_rng(seed).standard_normal(22050 * 2) * 0.01).astype(np.float32)
        assert hear_strikes(background, 22050, 120.0, Instrument.nominal(DIATONIC7)) == [], seed
        assert hear_strikes(noise, 22050, 120.0, Instrument.nominal(DIATONIC7)) == [], seed


def test_the_strike_recogniser_hears_two_tubes_struck_25_to_40_ms_apart_as_two_strikes():
    """E-061: a strike 20-40 ms after another is one onset to the detector; the later tube's new
    sound steps up inside that onset's window, and is heard at its own time."""
    from pipeline.music.strike_hearing import StrikeHearingConfig, hear_strikes

    rng = np.random.default_rng(11)
    for gap_s in (0.025, 0.03, 0.035, 0.04):
        # D4 and E4 set ringing, then struck again 1.2 s in, E4 first
        audio = _session([1, 2, 2, 1], [0.3, 0.6, 1.2, 1.2 + gap_s], RACK, rng)
        notes = hear_strikes(audio, 22050, 120.0, Instrument.nominal(DIATONIC7), StrikeHearingConfig(max_notes_per_onset=2))
        assert [n.note for n in notes] == ["D4", "E4", "E4", "D4"], gap_s
        assert abs(notes[3].onset_s - (1.2 + gap_s)) < 0.012, (gap_s, notes[3].onset_s)
