"""`copolicy.numba_cache`: a warm cache built once, atomically, and copied only into empty caches."""

from __future__ import annotations

import os
import subprocess

import pytest

import copolicy.numba_cache as numba_cache
from copolicy.numba_cache import COMPLETE, seed, warm

# what the warm-up does to its cache, without librosa's 25 s of compiling: write into NUMBA_CACHE_DIR
FAKE_WARM_UP = "import os, pathlib; pathlib.Path(os.environ['NUMBA_CACHE_DIR'], 'kernel.nbi').write_text(os.environ['NUMBA_CACHE_DIR'])"


def test_warm_builds_in_a_process_of_its_own_once_and_appears_whole(tmp_path, monkeypatch):
    monkeypatch.setattr(numba_cache, "WARM_UP", FAKE_WARM_UP)
    cache = tmp_path / "warm"
    assert warm(cache) is True
    assert (cache / COMPLETE).exists() and ".partial-" in (cache / "kernel.nbi").read_text()  # built aside, then renamed
    assert not list(tmp_path.glob("*.partial-*"))
    (cache / "kernel.nbi").write_text("kept")
    assert warm(cache) is False and (cache / "kernel.nbi").read_text() == "kept"  # a finished cache is not rebuilt


def test_a_failed_warm_up_leaves_no_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(numba_cache, "WARM_UP", "raise SystemExit(3)")
    with pytest.raises(subprocess.CalledProcessError, match="exit status 3"):
        warm(tmp_path / "warm")
    assert list(tmp_path.iterdir()) == []  # neither the cache nor its partial copy


def test_seed_copies_a_complete_cache_into_missing_or_empty_targets_only(tmp_path):
    source = tmp_path / "warm"
    (source / "util_abc").mkdir(parents=True)
    (source / "util_abc" / "utils._localmax.nbi").write_text("index")
    missing, empty, used = tmp_path / "a" / "gw0", tmp_path / "b", tmp_path / "c"
    empty.mkdir()
    used.mkdir()
    (used / "own.nbi").write_text("mine")
    assert seed(missing, source) is False  # not complete yet: nothing to copy
    (source / COMPLETE).write_text("")
    assert [seed(t, source) for t in (missing, empty, used)] == [True, True, False]
    for target in (missing, empty):
        assert (target / "util_abc" / "utils._localmax.nbi").read_text() == "index" and not (target / COMPLETE).exists()
    assert sorted(os.listdir(used)) == ["own.nbi"]
    assert not list(tmp_path.rglob("*.partial-*"))
