"""Bad input to any command: exit 2 with a message that names the file, option or field, and
nothing lost or left half-written."""

import json
import shutil
import wave

import numpy as np
import pytest

from copolicy.cli import main


def run(argv: list[str], capsys) -> tuple[int, str]:
    """(exit status, stderr) of `copolicy argv`; argparse's own refusals exit through SystemExit."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


def _wav(path, seconds: float = 0.2) -> str:
    with wave.open(str(path), "wb") as handle:
        handle.setnchannels(1)
        handle.setsampwidth(2)
        handle.setframerate(22050)
        handle.writeframes((np.zeros(int(22050 * seconds))).astype(np.int16).tobytes())
    return str(path)


def _listing(root) -> dict:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


ARGUMENT_CASES = [
    (["transcribe", "{wav}", "--tempo", "0"], "argument --tempo: expected a positive number, got '0'"),
    (["transcribe", "{wav}", "--tempo", "-120"], "argument --tempo: expected a positive number"),
    (["transcribe", "{wav}", "--tempo", "nan"], "argument --tempo: expected a positive number"),
    (
        [
            "listeners",
            "score",
            "--session",
            "sem-joyful",
            "--clip",
            "{wav}",
            "--tempo",
            "120",
            "--response-start",
            "2",
            "--meter-beats",
            "0",
        ],
        "argument --meter-beats: expected a positive number",
    ),
    (
        ["listeners", "score", "--session", "sem-joyful", "--clip", "{wav}", "--tempo", "120", "--response-start", "-1"],
        "argument --response-start: expected a number >= 0",
    ),
    (["plan", "--instruction", "joyful", "--seed-notes", "C4,E4", "--tempo", "0"], "argument --tempo: expected a positive number"),
    (["live", "--instruction", "joyful", "--seed-notes", "C4,E4", "--tempo", "-1", "--out", "{tmp}/live"], "argument --tempo"),
    (["collect", "--out", "{tmp}/raw", "--episodes", "0"], "argument --episodes: expected a whole number >= 1"),
    (["train", "--policy", "gmp", "--dataset", "{tmp}", "--out", "{tmp}/run", "--steps", "-5"], "argument --steps"),
    (["report", "--eval", "{tmp}", "--out", "{tmp}/r", "--bootstrap", "0"], "argument --bootstrap"),
]


@pytest.mark.parametrize("argv, message", ARGUMENT_CASES, ids=[" ".join(a[:2]) + " " + m.split(":")[0] for a, m in ARGUMENT_CASES])
def test_a_bad_option_value_exits_2_naming_the_option(tmp_path, capsys, argv, message):
    wav = _wav(tmp_path / "clip.wav")
    code, err = run([a.format(wav=wav, tmp=tmp_path) for a in argv], capsys)
    assert code == 2 and message in err, err
    assert not (tmp_path / "live").exists() and not (tmp_path / "run").exists()


def test_a_seed_duration_that_is_not_a_number_is_refused(capsys, small_bank):
    code, err = run(["plan", "--instruction", "joyful", "--seed-notes", "C4:nan,E4", "--bank", str(small_bank[0])], capsys)
    assert code == 2 and "seed_durations_beats: expected positive durations" in err, err


def test_an_instrument_with_a_zero_hz_fundamental_is_refused(tmp_path, capsys):
    instrument = tmp_path / "rack.json"
    instrument.write_text(json.dumps({"notes": ["C4", "D4", "E4"], "fundamentals_hz": [0.0, 293.7, 329.6]}))
    code, err = run(["transcribe", _wav(tmp_path / "c.wav"), "--tempo", "120", "--instrument", str(instrument)], capsys)
    assert code == 2 and "fundamentals_hz must be positive" in err, err


def test_collect_refuses_a_file_as_its_output_and_a_folder_as_its_preview(tmp_path, capsys):
    target = tmp_path / "notes.txt"
    target.write_text("keep me")
    code, err = run(["collect", "--out", str(target), "--episodes", "1"], capsys)
    assert code == 2 and f"--out {target}: is a file" in err and target.read_text() == "keep me"
    (tmp_path / "sheet").mkdir()
    code, err = run(["collect", "--out", str(tmp_path / "raw"), "--episodes", "1", "--preview", str(tmp_path / "sheet")], capsys)
    assert code == 2 and "--preview" in err and "is a folder" in err and not (tmp_path / "raw").exists()


def test_build_never_replaces_its_raw_recordings_or_someone_elses_folder(collected, tmp_path, capsys):
    raw_src, _ = collected
    data = tmp_path / "datasets"
    shutil.copytree(raw_src, data / "raw")
    before = _listing(data)
    for out in (data, data / "raw", tmp_path):  # a parent of --raw, --raw itself, a grandparent
        code, err = run(["build", "--raw", str(data / "raw"), "--out", str(out)], capsys)
        assert code == 2 and "the input" in err and "would replace it" in err, err
    home = tmp_path / "somedir"
    home.mkdir()
    (home / "thesis.tex").write_text("years of work")
    code, err = run(["build", "--raw", str(data / "raw"), "--out", str(home)], capsys)
    assert code == 2 and "not a copolicy output" in err and "--force" in err, err
    assert _listing(data) == before and (home / "thesis.tex").read_text() == "years of work"
    assert not list(tmp_path.rglob("*.partial")) and not list(tmp_path.rglob("*.building"))


def test_perception_refuses_someone_elses_folder_before_rendering(tmp_path, capsys):
    home = tmp_path / "photos"
    home.mkdir()
    (home / "a.jpg").write_bytes(b"\xff\xd8")
    code, err = run(["perception", "--out", str(home), "--no-progress"], capsys)
    assert code == 2 and "photos: the folder is not empty" in err and (home / "a.jpg").read_bytes() == b"\xff\xd8"


@pytest.mark.parametrize(
    "damage, named",
    [
        (lambda d: (d / "model.safetensors").write_bytes(b""), "model.safetensors"),
        (lambda d: (d / "model.safetensors").write_bytes((d / "model.safetensors").read_bytes()[:200]), "model.safetensors"),
        (lambda d: (d / "copolicy_policy.json").write_text("{not json"), "copolicy_policy.json"),
        (lambda d: (d / "copolicy_policy.json").write_text("[1, 2]"), "copolicy_policy.json"),
        (lambda d: (d / "config.json").write_text("garbage"), "config.json"),
    ],
    ids=["empty weights", "truncated weights", "unreadable run record", "run record of the wrong shape", "unreadable config"],
)
def test_a_damaged_checkpoint_is_named(tiny_checkpoint, tmp_path, capsys, damage, named):
    checkpoint = tmp_path / "ckpt"
    shutil.copytree(tiny_checkpoint, checkpoint)
    damage(checkpoint / "model")
    code, err = run(["export", "--checkpoint", str(checkpoint), "--out", str(tmp_path / "onnx")], capsys)
    assert code == 2 and named in err, err
    assert not (tmp_path / "onnx").exists()


def test_a_damaged_anchor_bank_is_named(small_bank, tmp_path, capsys):
    bank = tmp_path / "bank"
    shutil.copytree(small_bank[0], bank)
    (bank / "embeddings.npy").write_bytes(b"\x93NUMPY garbage")
    code, err = run(["anchors", "query", "joyful", "--bank", str(bank)], capsys)
    assert code == 2 and str(bank) in err and "damaged" in err, err


def test_a_profile_without_a_params_file_is_an_error_not_the_built_in_defaults(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err = run(["collect", "--out", str(tmp_path / "raw"), "--profile", "smoke", "--episodes", "1"], capsys)
    assert code == 2 and "--profile smoke: no params file" in err and not (tmp_path / "raw").exists()
