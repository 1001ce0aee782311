"""Owned outputs: a command refuses folders it did not write and folders that hold its inputs."""

import pytest

from infra.outputs import MARKER, OutputError, atomic_output, claim_output, mark_output, owner_of


def test_a_fresh_or_empty_folder_may_be_claimed(tmp_path):
    assert claim_output(tmp_path / "new", "build") == (tmp_path / "new").resolve()
    (tmp_path / "empty").mkdir()
    claim_output(tmp_path / "empty", "build")


def test_a_folder_with_someone_elses_files_is_refused_unless_forced(tmp_path):
    home = tmp_path / "somedir"
    home.mkdir()
    (home / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputError, match="somedir: the folder is not empty and not a copolicy output"):
        claim_output(home, "build")
    claim_output(home, "build", force=True)
    mark_output(home, "perception")
    with pytest.raises(OutputError, match="written by `copolicy perception`"):
        claim_output(home, "build")


def test_a_previous_output_of_the_same_command_may_be_replaced(tmp_path):
    out = tmp_path / "chime"
    mark_output(out, "build")
    (out / "data.parquet").write_text("x")
    assert owner_of(out) == "build"
    claim_output(out, "build")


def test_an_output_that_is_or_holds_an_input_is_refused_even_when_forced(tmp_path):
    raw = tmp_path / "datasets" / "raw"
    raw.mkdir(parents=True)
    for out in (tmp_path / "datasets", raw, tmp_path):
        with pytest.raises(OutputError, match="the input"):
            claim_output(out, "build", inputs=[raw], force=True)
    claim_output(tmp_path / "datasets" / "chime", "build", inputs=[raw])  # a sibling is fine
    with pytest.raises(OutputError, match="raw/sub: lies inside the input"):
        claim_output(raw / "sub", "build", inputs=[raw], force=True)  # nor a folder inside an input folder
    (tmp_path / "params.yaml").write_text("x")
    claim_output(tmp_path / "out", "report", inputs=[tmp_path / "params.yaml"])  # an input file's folder is not an input


def test_a_file_is_not_an_output_folder(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="f: is a file"):
        claim_output(tmp_path / "f", "collect", option="--out")


def test_an_unreadable_marker_owns_nothing(tmp_path):
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / MARKER).write_text("{not json")
    assert owner_of(tmp_path / "d") is None


def test_an_atomic_output_is_checked_before_and_marked_after(tmp_path):
    keep = tmp_path / "keep"
    keep.mkdir()
    (keep / "notes.txt").write_text("mine")
    with pytest.raises(OutputError), atomic_output(keep, "perception"):
        pass
    assert (keep / "notes.txt").read_text() == "mine"  # nothing was touched
    with atomic_output(tmp_path / "out", "perception") as tmp:
        (tmp / "a.txt").write_text("1")
    assert owner_of(tmp_path / "out") == "perception" and (tmp_path / "out" / "a.txt").exists()
    with atomic_output(tmp_path / "out", "perception") as tmp:  # its own previous output: replaced
        (tmp / "b.txt").write_text("2")
    assert not (tmp_path / "out" / "a.txt").exists() and (tmp_path / "out" / "b.txt").exists()
