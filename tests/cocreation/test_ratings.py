import datetime as dt
from pathlib import Path

import numpy as np
import pytest

from cocreation.ratings.aggregate import agreement_per_axis, bootstrap_mean_ci, krippendorff_alpha, summarize
from cocreation.ratings.schemas import ASSIGNMENTS, CLIPS, RATINGS
from cocreation.ratings.study import (
    ASSIGNMENTS_FILE,
    CLIPS_FILE,
    KEY_FILE,
    RATINGS_FILE,
    ClipSpec,
    RatingImportError,
    append_ratings,
    create_study,
    import_csv,
    read_table,
)
from tests.helpers import STUDY_CREATED, make_study

CONDITIONS = ("anchored/gmp", "unanchored/gmp", "anchored/diffusion")


@pytest.fixture
def study(tmp_path):
    return make_study(tmp_path, CONDITIONS, 4, [f"rater{r}" for r in range(3)])


def test_blinded_tables_hide_the_condition(study):
    clips = read_table(study, CLIPS_FILE)
    assignments = read_table(study, ASSIGNMENTS_FILE)
    assert clips.schema.equals(CLIPS) and assignments.schema.equals(ASSIGNMENTS)
    for path in [*(study / "blind").iterdir(), *(study / "audio").iterdir()]:
        text = path.read_bytes() + path.name.encode()
        assert not any(c.encode() in text for c in ("anchored", "unanchored", "diffusion", "condition")), path
    for row in clips.to_pylist():
        assert row["audio_path"] == f"audio/{row['clip_id']}.wav" and (study / row["audio_path"]).is_file()
    ids = clips.column("clip_id").to_pylist()
    assert len(set(ids)) == 12 and all(i.startswith("clip-") for i in ids)
    key = read_table(study, KEY_FILE).to_pylist()
    assert sorted(k["clip_id"] for k in key) == sorted(ids)


def test_every_rater_gets_all_clips_in_an_own_random_order(study):
    rows = read_table(study, ASSIGNMENTS_FILE).to_pylist()
    orders = {}
    for r in sorted(rows, key=lambda r: (r["rater_id"], r["position"])):
        orders.setdefault(r["rater_id"], []).append(r["clip_id"])
    assert len(orders) == 3 and all(sorted(o) == sorted(orders["rater0"]) for o in orders.values())
    assert len({tuple(o) for o in orders.values()}) == 3  # different orders


def test_unequal_conditions_and_missing_audio_are_refused(tmp_path):
    for name in "abc":
        (tmp_path / f"{name}.wav").write_bytes(b"RIFF")
    specs = [
        ClipSpec(str(tmp_path / "a.wav"), "x"),
        ClipSpec(str(tmp_path / "b.wav"), "x"),
        ClipSpec(str(tmp_path / "c.wav"), "y"),
    ]
    with pytest.raises(ValueError, match="same number of clips"):
        create_study(tmp_path / "s", specs, ["r"])
    with pytest.raises(FileNotFoundError, match="nope.wav: clip audio not found"):
        create_study(tmp_path / "s", [ClipSpec(str(tmp_path / "nope.wav"), "x")], ["r"])


def _csv(path, rows):
    path.write_text("rater_id,clip_id,axis,score,time\n" + "".join(f"{','.join(map(str, r))}\n" for r in rows))
    return path


def test_import_appends_valid_ratings(study, tmp_path):
    clip = read_table(study, CLIPS_FILE).column("clip_id")[0].as_py()
    n = import_csv(
        study,
        _csv(
            tmp_path / "r.csv",
            [("rater0", clip, "intent", 80, "2026-12-01T10:00:00"), ("rater1", clip, "intent", 65.5, "2026-12-01T10:01:00+00:00")],
        ),
    )
    table = read_table(study, RATINGS_FILE)
    assert n == 2 and table.num_rows == 2 and table.schema.equals(RATINGS)
    assert table.column("source").to_pylist() == ["human", "human"]


@pytest.mark.parametrize(
    "row, message",
    [
        (("rater0", "clip-nope", "intent", 50, "2026-12-01T10:00:00"), "clip_id 'clip-nope' is not a clip"),
        (("stranger", "{clip}", "intent", 50, "2026-12-01T10:00:00"), "rater_id 'stranger' is not a rater"),
        (("rater0", "{clip}", "beauty", 50, "2026-12-01T10:00:00"), "axis 'beauty'"),
        (("rater0", "{clip}", "intent", 101, "2026-12-01T10:00:00"), r"score 101.0 is outside \[0.0, 100.0\]"),
        (("rater0", "{clip}", "intent", "great", "2026-12-01T10:00:00"), "score 'great' is not a number"),
        (("rater0", "{clip}", "intent", 50, "yesterday"), "not ISO 8601"),
        (("rater0", "{clip}", "intent", 50, "9999-12-31T23:59:59-12:00"), "outside the calendar once in UTC"),
        (("rater0", "{clip}", "intent", 50, "2026-10-31T23:59:59+00:00"), "outside the study's life"),  # before the study
        (("rater0", "{clip}", "intent", 50, "2999-01-01T00:00:00"), "outside the study's life"),  # after now
        (("rater0", "{clip}", "intent", 50), r"row 2: 4 fields; expected one per column"),  # a short row
        (("rater0", "{clip}", "intent", 50, "2026-12-01T10:00:00", "extra"), r"row 2: 6 fields"),
    ],
)
def test_bad_rows_are_rejected_and_nothing_is_written(study, tmp_path, row, message):
    clip = read_table(study, CLIPS_FILE).column("clip_id")[0].as_py()
    good = ("rater2", clip, "novelty", 40, "2026-12-01T09:00:00")
    bad = tuple(clip if v == "{clip}" else v for v in row)
    before = (study / RATINGS_FILE).read_bytes()
    with pytest.raises(RatingImportError, match=message) as info:
        import_csv(study, _csv(tmp_path / "bad.csv", [good, bad]))
    assert "row 2" in str(info.value) and (study / RATINGS_FILE).read_bytes() == before


def test_duplicates_within_a_file_and_across_imports(study, tmp_path):
    clip = read_table(study, CLIPS_FILE).column("clip_id")[0].as_py()
    row = ("rater0", clip, "intent", 50, "2026-12-01T10:00:00")
    with pytest.raises(RatingImportError, match="duplicate"):
        import_csv(study, _csv(tmp_path / "dup.csv", [row, row]))
    import_csv(study, _csv(tmp_path / "one.csv", [row]))
    with pytest.raises(RatingImportError, match="row 1: duplicate"):
        import_csv(study, _csv(tmp_path / "again.csv", [row]))
    with pytest.raises(RatingImportError, match="missing column"):
        (tmp_path / "cols.csv").write_text("rater,clip\n")
        import_csv(study, tmp_path / "cols.csv")


def test_summary_keeps_every_rating_and_reports_cis(study):
    key = {r["clip_id"]: r["condition"] for r in read_table(study, KEY_FILE).to_pylist()}
    now = dt.datetime(2026, 12, 1, tzinfo=dt.UTC)
    rng = np.random.default_rng(0)
    rows = []
    for rater in ("rater0", "rater1", "rater2"):
        for clip, condition in key.items():
            base = {"anchored/gmp": 75, "unanchored/gmp": 60, "anchored/diffusion": 65}[condition]
            score = 0.0 if (rater, condition) == ("rater2", "anchored/gmp") else float(np.clip(base + rng.normal(0, 5), 0, 100))
            rows.append({"rater_id": rater, "clip_id": clip, "axis": "coherence", "score": score, "time": now, "source": "proxy:test"})
    append_ratings(study, rows)
    cells = {c.condition: c for c in summarize(study)}
    gmp = cells["anchored/gmp"]
    assert gmp.n_ratings == 12 and gmp.n_clips == 4 and gmp.n_raters == 3
    all_scores = [r["score"] for r in rows if key[r["clip_id"]] == "anchored/gmp"]
    assert gmp.mean == pytest.approx(np.mean(all_scores))  # the extreme zeros are kept, not trimmed
    assert gmp.ci_low < gmp.mean < gmp.ci_high
    assert -1.0 <= agreement_per_axis(study)["coherence"] <= 1.0


def test_krippendorff_alpha_matches_the_reference_example():
    n = np.nan  # Krippendorff (2011), "Computing Krippendorff's alpha-reliability", 4 coders x 12 units
    data = np.array(
        [
            [1, 2, 3, 3, 2, 1, 4, 1, 2, n, n, n],
            [1, 2, 3, 3, 2, 2, 4, 1, 2, 5, n, 3],
            [n, 3, 3, 3, 2, 3, 4, 2, 2, 5, 1, n],
            [1, 2, 3, 3, 2, 4, 4, 1, 2, 5, 1, n],
        ]
    )
    assert krippendorff_alpha(data, "nominal") == pytest.approx(0.743, abs=1e-3)
    assert krippendorff_alpha(data, "interval") == pytest.approx(0.849, abs=1e-3)
    assert krippendorff_alpha(np.array([[1.0, 2, 3], [1, 2, 3]])) == 1.0


def test_bootstrap_ci_covers_the_mean_and_shrinks_with_n():
    rng = np.random.default_rng(1)
    small = bootstrap_mean_ci(rng.normal(50, 10, 10))
    large = bootstrap_mean_ci(rng.normal(50, 10, 1000))
    assert small[1] < small[0] < small[2] and (large[2] - large[1]) < (small[2] - small[1]) / 5
    scores = rng.integers(0, 101, 200).astype(float)  # a study's ratings in two of the orders its secret may store them in
    assert bootstrap_mean_ci(scores) == bootstrap_mean_ci(rng.permutation(scores))


def test_ids_and_orders_come_from_a_secret_not_from_the_inputs(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = make_study(tmp_path / "a", CONDITIONS, 2, ["r0", "r1"])
    second = make_study(tmp_path / "b", CONDITIONS, 2, ["r0", "r1"])
    ids = [set(read_table(s, CLIPS_FILE).column("clip_id").to_pylist()) for s in (first, second)]
    assert not ids[0] & ids[1]  # the same clips, the same raters: nothing to recompute the ids from
    assert all(len(i) == 2 * len(CONDITIONS) and all(len(c) == len("clip-") + 16 for c in i) for i in ids)


def test_a_clip_takes_only_its_design_axes(tmp_path):
    import soundfile as sf

    source = tmp_path / "c.wav"
    (tmp_path / "bad.wav").write_bytes(b"RIFF")
    with pytest.raises(ValueError, match="bad.wav: not readable audio"):
        create_study(tmp_path / "u", [ClipSpec(str(tmp_path / "bad.wav"), "x")], ["r"])
    sf.write(source, np.zeros(2205, dtype=np.float32), 22050)
    specs = [ClipSpec(str(source), c, axes=("intent", "novelty", "coherence")) for c in ("x", "y")]
    create_study(tmp_path / "s", specs, ["r"], created=STUDY_CREATED)
    clip = read_table(tmp_path / "s", CLIPS_FILE).column("clip_id")[0].as_py()
    now = dt.datetime(2026, 12, 1, tzinfo=dt.UTC)
    with pytest.raises(RatingImportError, match="axis 'complementarity' is not one of this clip's axes"):
        append_ratings(
            tmp_path / "s", [{"rater_id": "r", "clip_id": clip, "axis": "complementarity", "score": 50.0, "time": now, "source": "human"}]
        )
    with pytest.raises(ValueError, match="axes"):
        create_study(tmp_path / "t", [ClipSpec(str(source), "x", axes=("beauty",))], ["r"])


def test_human_and_computational_agreement_are_kept_apart_and_raters_are_screened(study):
    from cocreation.ratings.aggregate import rater_screen

    key = {r["clip_id"]: r["condition"] for r in read_table(study, KEY_FILE).to_pylist()}
    now = dt.datetime(2026, 12, 1, tzinfo=dt.UTC)
    rows = []
    for rater, source in (("rater0", "human"), ("rater1", "human"), ("rater2", "proxy:test")):
        for clip, condition in key.items():
            score = {"anchored/gmp": 80.0, "unanchored/gmp": 50.0, "anchored/diffusion": 20.0}[condition]
            if rater == "rater1":
                score = 100.0 - score  # rates the reference below the anchor
            rows.append({"rater_id": rater, "clip_id": clip, "axis": "intent", "score": score, "time": now, "source": source})
    append_ratings(study, rows)
    assert agreement_per_axis(study, human=True)["intent"] < 0 < 1.0  # the two humans disagree
    with pytest.raises(ValueError, match="at least one unit rated twice"):
        agreement_per_axis(study, human=False)  # one computational rater: no agreement yet
    screen = {r["rater_id"]: r for r in rater_screen(study, "anchored/gmp", "anchored/diffusion")}
    assert screen["rater0"]["passed"] and not screen["rater1"]["passed"] and "rater2" not in screen


def test_each_sessions_seed_phrase_is_one_anonymous_file_for_every_condition(tmp_path):
    root = make_study(tmp_path, ("anchored/gmp", "unanchored/expert"), 3, ["r1"], seeds=True)
    clips = read_table(root, CLIPS_FILE).to_pylist()
    key = {k["clip_id"]: k["condition"] for k in read_table(root, KEY_FILE).to_pylist()}
    seeds = sorted(p.name for p in (root / "audio").glob("seed-*"))
    assert len(seeds) == 3 and all(len(Path(s).stem) == len("seed-") + 16 for s in seeds)  # one per session, named by a secret
    by_seed: dict[str, set[str]] = {}
    for c in clips:
        by_seed.setdefault(c["seed_audio_path"], set()).add(key[c["clip_id"]])
    assert sorted(Path(s).name for s in by_seed) == seeds
    assert all(conditions == {"anchored/gmp", "unanchored/expert"} for conditions in by_seed.values())  # shared by every condition
    (tmp_path / "plain").mkdir()
    plain = read_table(make_study(tmp_path / "plain", ("a", "b"), 1, ["r1"]), CLIPS_FILE)
    assert plain.column("seed_audio_path").to_pylist() == [None, None]  # a study without seeds shows no seed player


def test_an_import_that_is_not_a_csv_file_is_one_clear_error(study, tmp_path, capsys):
    from copolicy.cli import main

    with pytest.raises(RatingImportError, match="is a folder; expected a CSV file"):
        import_csv(study, tmp_path)
    before = (study / RATINGS_FILE).read_bytes()
    assert main(["ratings", "import", str(tmp_path), "--study", str(study)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a folder" in err and (study / RATINGS_FILE).read_bytes() == before


def test_reads_never_meet_a_half_written_table(study):
    """A reader beside a writer: every read sees a whole table (one read of the bytes, under the shared lock)."""
    import threading

    clips = read_table(study, CLIPS_FILE).column("clip_id").to_pylist()
    rows = [
        {
            "rater_id": f"rater{r}",
            "clip_id": c,
            "axis": a,
            "score": 50.0,
            "time": dt.datetime(2026, 12, 1, tzinfo=dt.UTC),
            "source": "human",
        }
        for r in range(3)
        for c in clips
        for a in ("intent", "novelty")
    ]
    failures, done = [], threading.Event()

    def reader():
        while not done.is_set():
            try:
                read_table(study, RATINGS_FILE)
            except Exception as exc:  # noqa: BLE001 - any failure to read is the bug
                failures.append(exc)

    thread = threading.Thread(target=reader)
    thread.start()
    for row in rows:
        append_ratings(study, [row])
    done.set()
    thread.join()
    assert not failures and read_table(study, RATINGS_FILE).num_rows == len(rows)


def _tone(path, seconds: float, rate: int = 22050):
    import soundfile as sf

    t = np.arange(int(seconds * rate)) / rate
    sf.write(path, (0.3 * np.sin(2 * np.pi * 440 * t)).astype(np.float32), rate)
    return path


def test_served_copies_match_no_public_file_and_a_group_shares_one_length_and_size(tmp_path):
    """Blinding against regeneration: cocreate is deterministic, so a served file equal to its clip
    would be identified by its hash; and a silence control must not be the smallest file."""
    import hashlib

    import soundfile as sf

    from cocreation.ratings.served_audio import GAIN_DB_MAX
    from cocreation.ratings.study import AUDIO_SECRET_FILE

    sources = {("s1", "policy"): 2.0, ("s1", "silence"): 0.0, ("s1", "short"): 0.5, ("s2", "policy"): 1.0, ("s2", "silence"): 0.0}
    sources |= {("s2", "short"): 0.25}
    specs = []
    for (session, condition), seconds in sources.items():
        path = _tone(tmp_path / f"{session}-{condition}.wav", seconds) if seconds else tmp_path / f"{session}-{condition}.wav"
        if not seconds:
            sf.write(path, np.zeros(1, dtype=np.float32), 22050)
        specs.append(ClipSpec(str(path), condition, group=session, listener_brief=session))
    studies = [tmp_path / "a", tmp_path / "b"]
    for study in studies:
        create_study(study, specs, ["r"])
    public = {hashlib.sha256(p.read_bytes()).hexdigest() for p in tmp_path.glob("*.wav")}
    for study in studies:
        clips = {c["clip_id"]: c for c in read_table(study, CLIPS_FILE).to_pylist()}
        key = {k["clip_id"]: k for k in read_table(study, KEY_FILE).to_pylist()}
        by_group: dict[str, set] = {}
        for clip_id, clip in clips.items():
            served = study / clip["audio_path"]
            assert hashlib.sha256(served.read_bytes()).hexdigest() not in public  # no public file is a served file
            analysis = study / key[clip_id]["analysis_path"]
            assert hashlib.sha256(analysis.read_bytes()).hexdigest() == key[clip_id]["source_sha256"]  # the analysis reads the clip itself
            info = sf.info(served)
            by_group.setdefault(key[clip_id]["listener_brief"], set()).add((served.stat().st_size, info.frames, clip["duration_s"]))
        assert all(len(shapes) == 1 for shapes in by_group.values()), by_group  # one size, one length, one duration a group
        assert (study / AUDIO_SECRET_FILE).stat().st_mode & 0o777 == 0o600
        for private in ("key", "key/analysis", "private"):
            assert (study / private).stat().st_mode & 0o777 == 0o700
        assert (study / KEY_FILE).stat().st_mode & 0o777 == 0o600
    # a policy clip's served copy is the clip, inaudibly changed: within the gain bound, plus ~1 LSB of dither
    a = studies[0]
    clip = next(
        c
        for c, k in {k["clip_id"]: k for k in read_table(a, KEY_FILE).to_pylist()}.items()
        if k["condition"] == "policy" and k["listener_brief"] == "s1"
    )
    served, _ = sf.read(a / f"audio/{clip}.wav")
    source, _ = sf.read(tmp_path / "s1-policy.wav")
    lag = int(np.argmax(np.abs(served[:2000]) > 1e-3)) - int(np.argmax(np.abs(source[:2000]) > 1e-3))
    aligned = served[lag : lag + len(source)]
    ratio = np.dot(aligned, source) / np.dot(source, source)
    assert abs(20 * np.log10(ratio)) <= GAIN_DB_MAX + 0.01 and np.max(np.abs(aligned - ratio * source)) < 4 / 32768
    hashes = [{hashlib.sha256(p.read_bytes()).hexdigest() for p in (s / "audio").glob("clip-*.wav")} for s in studies]
    assert not hashes[0] & hashes[1]  # two builds of the same clips: two secrets, no served file in common


def test_files_on_disk_follow_no_condition_order(study):
    """Inode numbers (creation order) and change times of the served files follow a secret
    permutation, not the conditions' order."""
    key = {k["clip_id"]: k["condition"] for k in read_table(study, KEY_FILE).to_pylist()}
    for attribute in ("st_ino", "st_ctime_ns"):
        ordered = sorted(key, key=lambda c: getattr((study / "audio" / f"{c}.wav").stat(), attribute))
        changes = sum(1 for a, b in zip(ordered, ordered[1:]) if key[a] != key[b])
        assert changes > len(CONDITIONS) - 1, attribute  # grouped by condition would change only twice (p ≈ 2e-4 by chance)
    mtimes = {(study / "audio" / f"{c}.wav").stat().st_mtime for c in key}
    assert len(mtimes) == 1


def test_a_missing_study_is_named_and_a_read_only_one_can_still_be_read(study, tmp_path, capsys, monkeypatch):
    import builtins

    from cocreation.ratings import study as study_module
    from copolicy.cli import main

    assert main(["ratings", "summary", "--study", str(tmp_path / "nope")]) == 2
    assert "nope: no study there; create the study first" in capsys.readouterr().err

    def read_only_storage(path, mode="r", *args, **kwargs):
        if "a" in mode or "w" in mode:
            raise PermissionError(13, "Read-only file system", str(path))
        return builtins.open(path, mode, *args, **kwargs)

    monkeypatch.setattr(study_module, "open", read_only_storage, raising=False)
    assert read_table(study, CLIPS_FILE).num_rows == 12  # a reader needs no lock where nobody can write
    with pytest.raises(PermissionError):
        append_ratings(study, [])  # a writer never goes on without the lock
