"""The typed trial row: stored and read back unchanged, and a stored row of another version or
another training seed named by its file."""

import json

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from evaluation.reporting.collect import read_trials
from evaluation.trial_row import FIELDS, TrialRow
from tests.helpers import trial_row


def test_a_row_survives_json_and_parquet_unchanged(tmp_path):
    rows = [trial_row(trial=0), trial_row(trial=1, acc_a=0.0, success=False, reason="no_contact", occluded=[3], rack_spacing_m=0.07)]
    assert [TrialRow.from_dict(json.loads(json.dumps(r.to_dict())), "x") for r in rows] == rows
    path = tmp_path / "trials.parquet"
    pq.write_table(pa.Table.from_pylist([r.to_dict() for r in rows]), path)
    assert pq.read_schema(path).names == list(FIELDS) and read_trials(path, 0) == rows


def test_a_row_of_another_version_names_its_file_and_fields():
    values = trial_row().to_dict()
    del values["training_seed"]
    with pytest.raises(
        ValueError, match=r"trials/00003\.json: not a trial row of this version \(missing \['training_seed'\], unknown none\)"
    ):
        TrialRow.from_dict(values, "trials/00003.json")
    with pytest.raises(ValueError, match=r"unknown \['probe_tube'\]"):
        TrialRow.from_dict({**trial_row().to_dict(), "probe_tube": 1}, "t.json")


def test_trials_in_the_folder_of_another_seed_are_an_error(tmp_path):
    path = tmp_path / "trials.parquet"
    pq.write_table(pa.Table.from_pylist([trial_row(training_seed=1).to_dict()]), path)
    with pytest.raises(ValueError, match=r"trials of training seed\(s\) \[1\] in the folder of seed 0"):
        read_trials(path, 0)
