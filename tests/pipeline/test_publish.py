import hashlib
import shutil
import subprocess

import pytest

from pipeline.publish import dvc_pull, dvc_push, push_dataset_to_hub


def digest(root):
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != ".gitignore"
    }


def test_push_delete_cache_pull_is_byte_identical(tmp_path, built_dataset):
    from dvc.repo import Repo

    repo_root = tmp_path / "repo"
    repo_root.mkdir()
    subprocess.run(["git", "init", "-q"], cwd=repo_root, check=True)
    data = repo_root / "datasets" / "chime"
    shutil.copytree(built_dataset[0], data)
    before = digest(data)
    remote = tmp_path / "remote"
    with Repo.init(str(repo_root)) as repo:
        with repo.config.edit() as conf:
            conf["core"]["analytics"] = False
            conf["remote"]["local"] = {"url": str(remote)}
            conf["core"]["remote"] = "local"
        repo.add(str(data))
    assert dvc_push(repo_root) > 0 and any(remote.rglob("*"))
    shutil.rmtree(repo_root / ".dvc" / "cache")
    shutil.rmtree(data)
    dvc_pull(repo_root)
    assert digest(data) == before


def test_push_without_a_remote_is_a_clear_error(tmp_path):
    from dvc.repo import Repo

    subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
    Repo.init(str(tmp_path)).close()
    with pytest.raises(RuntimeError, match="no DVC remote configured"):
        dvc_push(tmp_path)


def test_hub_push_refuses_offline_and_explains(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    with pytest.raises(RuntimeError, match="HF_HUB_OFFLINE"):
        push_dataset_to_hub(tmp_path, "copolicy/chime", endpoint="http://127.0.0.1:9")
