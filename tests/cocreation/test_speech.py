"""Spoken instructions: the vocabulary model, word error rate, audio checks, and recognition of
utterances synthesised here with espeak-ng and flite (Debian packages; `.ci/run` installs them)."""

import json
import os

import numpy as np
import pytest

from cocreation.anchors.styles import STYLES
from cocreation.speech.metrics import word_error_rate, word_errors
from cocreation.speech.recognize import SpeechError, load_speech
from cocreation.speech.synthesize import VOICES, flite_voices, in_room, speak, split_voice, voice_available
from cocreation.speech.vocabulary import project_vocabulary, write_unigram_arpa
from pipeline.sim.config import WorldConfig

needs_tts = pytest.mark.skipif(
    not all(map(voice_available, VOICES)) and not os.environ.get("COPOLICY_REQUIRE_TTS"), reason="needs espeak-ng and flite (apt)"
)


def test_the_vocabulary_holds_what_the_planners_read():
    words = set(project_vocabulary())
    assert set(STYLES) <= words
    assert {"slow", "fast", "allegro", "accompany", "echo", "repeat", "harmony", "melody", "c", "sharp"} <= words
    assert all(w == w.lower() and " " not in w for w in words)


def test_the_unigram_model_is_valid_arpa(tmp_path):
    path = write_unigram_arpa(("calm", "play"), tmp_path / "v.arpa")
    text = path.read_text().splitlines()
    assert text[:2] == ["\\data\\", "ngram 1=4"] and "\\end\\" in text
    probs = [10 ** float(line.split()[0]) for line in text if line.endswith(" 0.0000") and not line.startswith("-99")]
    assert sum(probs) == pytest.approx(1.0, abs=1e-3)
    with pytest.raises(ValueError, match="at least one word"):
        write_unigram_arpa((), tmp_path / "e.arpa")


def test_word_errors_count_substitutions_deletions_and_insertions():
    assert word_errors("play something happy", "play something happy") == (0, 3)
    assert word_errors("play something happy", "play some happy now") == (2, 3)  # one substitution, one insertion
    assert word_errors("a slow, sorrowful reply", "slow sorrowful reply") == (1, 4)
    assert word_error_rate("one two", "") == 1.0
    with pytest.raises(ValueError):
        word_error_rate("", "x")


def test_unreadable_short_and_silent_audio_get_a_clear_error(tmp_path):
    import soundfile as sf

    (tmp_path / "junk.wav").write_bytes(b"not audio at all")
    with pytest.raises(SpeechError, match="junk.wav: not a readable audio file"):
        load_speech(tmp_path / "junk.wav")
    sf.write(tmp_path / "short.wav", np.full(800, 0.1, np.float32), 16000)
    with pytest.raises(SpeechError, match="at least 0.3 s"):
        load_speech(tmp_path / "short.wav")
    sf.write(tmp_path / "silent.wav", np.zeros(16000, np.float32), 16000)
    with pytest.raises(SpeechError, match="silent"):
        load_speech(tmp_path / "silent.wav")
    with pytest.raises(FileNotFoundError):
        load_speech(tmp_path / "missing.wav")


def test_the_room_adds_reverberation_and_noise_deterministically():
    rate = 16000
    dry = np.sin(2 * np.pi * 300 * np.arange(rate) / rate).astype(np.float32) * 0.5
    wet = in_room(dry, rate, seed=1, snr_db=10.0)
    assert wet.shape == dry.shape and np.array_equal(wet, in_room(dry, rate, seed=1, snr_db=10.0))
    residual = wet - dry * (np.dot(wet, dry) / np.dot(dry, dry))
    assert 0.05 < np.sqrt(np.mean(residual**2)) / np.sqrt(np.mean(wet**2)) < 0.9


def test_a_voice_names_its_engine():
    assert split_voice("flite:slt") == ("flite", "slt") and split_voice("espeak-ng:en-us+f2") == ("espeak-ng", "en-us+f2")
    for bad in ("slt", "festival:kal", "flite:"):
        with pytest.raises(ValueError, match="expected <engine>:<name>"):
            split_voice(bad)


@needs_tts
def test_each_voice_speaks_and_an_unknown_flite_voice_is_an_error():
    rates = {voice: speak("play", voice)[1] for voice in VOICES}
    assert rates == {v: 22050 if v.startswith("espeak-ng:") else 16000 for v in VOICES}
    assert {"slt", "rms"} <= set(flite_voices())
    with pytest.raises(RuntimeError, match="flite has no voice 'nosuchvoice'"):
        speak("play", "flite:nosuchvoice")  # flite itself would fall back to its default voice


@pytest.fixture(scope="module")
def recognizer():
    from cocreation.speech.recognize import SpeechRecognizer

    return SpeechRecognizer()


@needs_tts
@pytest.mark.parametrize("voice", VOICES)
def test_a_spoken_instruction_is_transcribed_close_to_its_words(recognizer, voice):
    text = "answer with a sad slow and tender phrase"
    audio, rate = speak(text, voice)
    heard = recognizer.transcribe(audio, rate)
    assert word_error_rate(text, heard.text) <= 0.4, heard
    assert {"sad", "slow", "tender"} <= set(heard.text.split())
    assert (
        heard.search in ("vocabulary", "open") and 0.0 <= heard.confidence <= 1.0 and heard.duration_s == pytest.approx(len(audio) / rate)
    )


@needs_tts
def test_plan_cli_takes_the_instruction_as_speech(tmp_path, capsys):
    import soundfile as sf

    from copolicy.cli import main

    audio, rate = speak("answer with a sad slow and tender phrase", VOICES[0])
    sf.write(tmp_path / "said.wav", audio, rate)
    assert main(["plan", "--instruction-audio", str(tmp_path / "said.wav"), "--seed-notes", "C4,E4,G4", "--planner", "unanchored"]) == 0
    record = json.loads(capsys.readouterr().out)
    speech = record["instruction_speech"]
    assert {"sad", "slow", "tender"} <= set(speech["text"].split())
    assert speech["confidence"] > 0
    from cocreation.planner.parsers import UnanchoredParser
    from cocreation.planner.request import PlanRequest

    from_transcript = UnanchoredParser().parse(PlanRequest(speech["text"], ("C4", "E4", "G4"), (1.0,) * 3, WorldConfig().rack.notes)).plan
    assert record["plan"] == from_transcript.to_dict()  # the planner was given the transcript
    sf.write(tmp_path / "silent.wav", np.zeros(rate, np.float32), rate)
    assert main(["plan", "--instruction-audio", str(tmp_path / "silent.wav"), "--seed-notes", "C4", "--planner", "unanchored"]) == 2
    assert "silent" in capsys.readouterr().err


@needs_tts
def test_a_session_file_can_give_the_instruction_as_speech(tmp_path):
    import soundfile as sf
    import yaml

    from cocreation.sessions import load_sessions
    from infra.config_loading import ConfigError

    audio, rate = speak("make it sound mysterious", VOICES[0])
    sf.write(tmp_path / "s1.wav", audio, rate)
    session = {
        "id": "sp",
        "kind": "semantic",
        "instruction": "make it sound mysterious",
        "intended_style": "mysterious",
        "seed_notes": ["C4", "E4"],
        "seed_beats": [1, 1],
        "instruction_audio": "s1.wav",
    }
    (tmp_path / "set.yaml").write_text(yaml.safe_dump({"name": "spoken", "seed": 0, "sessions": [session]}))
    loaded = load_sessions(tmp_path / "set.yaml").sessions[0]
    assert loaded.instruction_audio == str(tmp_path / "s1.wav")
    (tmp_path / "bad.yaml").write_text(
        yaml.safe_dump({"name": "spoken", "seed": 0, "sessions": [{**session, "instruction_audio": "nope.wav"}]})
    )
    with pytest.raises(ConfigError, match="instruction_audio .*nope.wav not found"):
        load_sessions(tmp_path / "bad.yaml")
