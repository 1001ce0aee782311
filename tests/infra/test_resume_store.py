"""A store keeps one complete copy of a folder, replaced atomically, and gives it back."""

from __future__ import annotations

import json

from infra.resume_store import LATEST, RESUME_ENV, keep_copy, latest_copy, restore_copy, store_from_env


def _folder(path, text):
    path.mkdir(parents=True)
    (path / "state.txt").write_text(text)
    (path / "nested").mkdir()
    (path / "nested" / "weights.bin").write_bytes(text.encode() * 3)
    return path


def test_the_store_keeps_the_newest_copy_only_and_restores_it(tmp_path):
    store = tmp_path / "store"
    keep_copy(_folder(tmp_path / "work" / "one", "step 2"), store, "step_2")
    keep_copy(_folder(tmp_path / "work" / "two", "step 4"), store, "step_4")
    assert sorted(p.name for p in store.iterdir()) == [LATEST, "step_4"]
    target = tmp_path / "fresh" / "checkpoints"
    target.parent.mkdir()
    assert restore_copy(store, target)
    assert (target / "state.txt").read_text() == "step 4" and (target / "nested" / "weights.bin").read_bytes() == b"step 4" * 3
    assert [p.name for p in target.parent.iterdir()] == ["checkpoints"]  # no partial left beside it


def test_a_copy_cut_off_before_its_pointer_leaves_the_previous_one_in_use(tmp_path):
    store = tmp_path / "store"
    keep_copy(_folder(tmp_path / "one", "step 2"), store, "step_2")
    (store / ".step_4.partial").mkdir()  # an interrupted copy: never named in the pointer
    assert latest_copy(store) == store / "step_2"
    keep_copy(_folder(tmp_path / "two", "step 4"), store, "step_4")  # the next copy clears what was left
    assert sorted(p.name for p in store.iterdir()) == [LATEST, "step_4"]


def test_an_empty_missing_or_unreadable_store_restores_nothing(tmp_path):
    assert latest_copy(tmp_path / "absent") is None and not restore_copy(tmp_path / "absent", tmp_path / "t")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / LATEST).write_text("{not json")
    assert latest_copy(tmp_path / "bad") is None
    (tmp_path / "bad" / LATEST).write_text(json.dumps({"dir": "step_9"}))  # names a copy that is not there
    assert latest_copy(tmp_path / "bad") is None and not (tmp_path / "t").exists()


def test_the_store_is_named_by_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv(RESUME_ENV, raising=False)
    assert store_from_env() is None
    monkeypatch.setenv(RESUME_ENV, str(tmp_path / "k"))
    assert store_from_env() == tmp_path / "k"
