"""Bad input, from the outside: one line on stderr naming the argument, exit 2, nothing written."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from copolicy.cli import main


@pytest.fixture
def nan_wav(tmp_path):
    path = tmp_path / "nan.wav"
    sf.write(path, np.full(22050, np.nan, dtype=np.float32), 22050, subtype="FLOAT")
    return path


def _refused(argv: list[str], capsys, expected: str) -> None:
    code = None
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own checks
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2, (argv, err)
    assert expected in err, (argv, err)
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) == 1 and expected in errors[0], err  # one line says what is wrong (argparse adds its usage above it)
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["transcribe", "{nan}", "--tempo", "100"], "samples are NaN or infinite"),
        (
            ["listeners", "score", "--session", "sem-joyful", "--clip", "{nan}", "--tempo", "100", "--response-start", "0"],
            "samples are NaN or infinite",
        ),
        (["plan", "--instruction", "happy", "--seed-audio", "{nan}"], "samples are NaN or infinite"),
        (["transcribe", "{nan}", "--tempo", "1e9"], "expected a tempo in (0, 1000] BPM"),
        (
            ["listeners", "score", "--session", "sem-joyful", "--clip", "{nan}", "--tempo", "100", "--response-start", "0"]
            + ["--meter-beats", "1e9"],
            "expected beats per bar in (0, 64]",
        ),
    ],
)
def test_non_finite_audio_and_absurd_tempi_are_refused(argv, expected, nan_wav, capsys):
    _refused([str(nan_wav) if a == "{nan}" else a for a in argv], capsys, expected)


def test_an_output_under_a_file_or_inside_the_input_is_refused_and_nothing_is_written(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("mine")
    _refused(["collect", "--episodes", "1", "--out", str(blocker / "sub")], capsys, "a-file is a file, so no folder can be made under it")
    raw = tmp_path / "raw"
    raw.mkdir()
    _refused(["build", "--raw", str(raw), "--out", str(raw / "dataset")], capsys, "lies inside the input")
    assert blocker.read_text() == "mine" and list(raw.iterdir()) == []


def test_plan_writes_midi_only_to_a_file_path_it_owns(tmp_path, capsys):
    seed = ["plan", "--instruction", "happy", "--seed-notes", "C4,E4,G4", "--bank", str(tmp_path / "no-bank")]
    _refused([*seed, "--midi", str(tmp_path)], capsys, "is a folder; expected the path of a .mid file")
    theirs = tmp_path / "song.mid"
    theirs.write_bytes(b"someone else's file")
    _refused([*seed, "--midi", str(theirs)], capsys, "exists and was not written by `copolicy plan`")
    assert theirs.read_bytes() == b"someone else's file"
