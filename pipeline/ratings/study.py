"""Create a blinded, randomised rating study and append validated ratings to it.

Layout: `<study>/audio/<clip_id>.wav`, `<study>/blind/clips.parquet`, `<study>/blind/assignments.parquet`,
`<study>/ratings.parquet`, `<study>/key/key.parquet`. Every write is atomic; a rejected import
writes nothing.
"""

from __future__ import annotations

import csv
import datetime as dt
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.atomic import atomic_open
from pipeline.ratings.schemas import ASSIGNMENTS, AXES, CLIPS, KEY, RATINGS, SCORE_RANGE

CLIPS_FILE = "blind/clips.parquet"
ASSIGNMENTS_FILE = "blind/assignments.parquet"
RATINGS_FILE = "ratings.parquet"
KEY_FILE = "key/key.parquet"
CSV_COLUMNS = ("rater_id", "clip_id", "axis", "score", "time")


class RatingImportError(ValueError):
    """A ratings file was rejected; nothing was written."""


@dataclass(frozen=True)
class ClipSpec:
    source_path: str  # audio file to present; copied into the study under the anonymous id
    duration_s: float
    condition: str
    brief: str = ""  # shown to raters with the clip (e.g. the session's instruction and seed)


def _write(table: pa.Table, path: Path) -> None:
    with atomic_open(path, "wb") as handle:
        pq.write_table(table, handle)


def create_study(root: Path | str, clips: list[ClipSpec], raters: list[str], seed: int) -> None:
    """Every rater rates every clip, each in an independent random order; clip ids are random and
    the audio is copied to `audio/<clip_id><ext>`, so no rater-facing name reveals a condition.
    Requires the same number of clips in every condition."""
    root = Path(root)
    for c in clips:
        if not Path(c.source_path).is_file():
            raise FileNotFoundError(f"{c.source_path}: clip audio not found (condition {c.condition!r})")
    per_condition = Counter(c.condition for c in clips)
    if len(set(per_condition.values())) > 1:
        raise ValueError(f"every condition needs the same number of clips, got {dict(per_condition)}")
    if len(set(raters)) != len(raters) or not raters:
        raise ValueError(f"raters must be unique and non-empty, got {raters}")
    rng = np.random.default_rng(seed)
    ids = [f"clip-{rng.integers(16**8):08x}" for _ in clips]
    while len(set(ids)) < len(ids):  # astronomically rare, but ids must be unique
        ids = [f"clip-{rng.integers(16**8):08x}" for _ in clips]
    audio = [f"audio/{ids[i]}{Path(c.source_path).suffix}" for i, c in enumerate(clips)]
    for c, rel in zip(clips, audio):
        with atomic_open(root / rel, "wb") as handle:
            handle.write(Path(c.source_path).read_bytes())
    shuffled = rng.permutation(len(clips))  # the clip table's row order carries no condition either
    _write(
        pa.Table.from_pylist(
            [
                {"clip_id": ids[i], "audio_path": audio[i], "duration_s": float(clips[i].duration_s), "brief": clips[i].brief}
                for i in shuffled
            ],
            schema=CLIPS,
        ),
        root / CLIPS_FILE,
    )
    _write(
        pa.Table.from_pylist([{"clip_id": ids[i], "condition": clips[i].condition} for i in range(len(clips))], schema=KEY), root / KEY_FILE
    )
    rows = []
    for rater in raters:
        for position, i in enumerate(rng.permutation(len(clips))):
            rows.append({"rater_id": rater, "clip_id": ids[i], "position": position})
    _write(pa.Table.from_pylist(rows, schema=ASSIGNMENTS), root / ASSIGNMENTS_FILE)
    _write(RATINGS.empty_table(), root / RATINGS_FILE)


def read_table(root: Path | str, name: str) -> pa.Table:
    path = Path(root) / name
    if not path.exists():
        raise FileNotFoundError(f"{path}: missing; create the study first")
    return pq.read_table(path)


def append_ratings(root: Path | str, rows: list[dict], where: str = "ratings") -> int:
    """Validate `rows` (rater_id, clip_id, axis, score, time: datetime, source) against the study
    and append them. Raises RatingImportError naming the row and field; writes nothing on error."""
    root = Path(root)
    clips = set(read_table(root, CLIPS_FILE).column("clip_id").to_pylist())
    assignments = read_table(root, ASSIGNMENTS_FILE).to_pylist()
    raters = {a["rater_id"] for a in assignments}
    assigned = {(a["rater_id"], a["clip_id"]) for a in assignments}
    existing = read_table(root, RATINGS_FILE)
    seen = {(r["rater_id"], r["clip_id"], r["axis"]) for r in existing.select(["rater_id", "clip_id", "axis"]).to_pylist()}
    for n, row in enumerate(rows, start=1):
        label = f"{where} row {n}"
        if row["clip_id"] not in clips:
            raise RatingImportError(f"{label}: clip_id {row['clip_id']!r} is not a clip of this study")
        if row["rater_id"] not in raters:
            raise RatingImportError(f"{label}: rater_id {row['rater_id']!r} is not a rater of this study")
        if (row["rater_id"], row["clip_id"]) not in assigned:
            raise RatingImportError(f"{label}: clip {row['clip_id']!r} is not assigned to rater {row['rater_id']!r}")
        if row["axis"] not in AXES:
            raise RatingImportError(f"{label}: axis {row['axis']!r} is not one of {AXES}")
        score = row["score"]
        if (
            not isinstance(score, (int, float))
            or isinstance(score, bool)
            or not np.isfinite(score)
            or not SCORE_RANGE[0] <= score <= SCORE_RANGE[1]
        ):
            raise RatingImportError(f"{label}: score {score!r} is outside {list(SCORE_RANGE)}")
        key = (row["rater_id"], row["clip_id"], row["axis"])
        if key in seen:
            raise RatingImportError(f"{label}: duplicate rating for rater {key[0]!r}, clip {key[1]!r}, axis {key[2]!r}")
        seen.add(key)
    new = pa.Table.from_pylist([{**r, "score": float(r["score"])} for r in rows], schema=RATINGS)
    _write(pa.concat_tables([existing, new]), root / RATINGS_FILE)
    return len(rows)


def import_csv(root: Path | str, csv_path: Path | str, source: str = "human") -> int:
    """Append human ratings from a CSV with columns rater_id, clip_id, axis, score, time (ISO 8601)."""
    csv_path = Path(csv_path)
    try:
        with open(csv_path, newline="") as handle:
            reader = csv.DictReader(handle)
            missing = [c for c in CSV_COLUMNS if c not in (reader.fieldnames or [])]
            if missing:
                raise RatingImportError(f"{csv_path}: missing column(s) {missing}; expected {list(CSV_COLUMNS)}")
            raw = list(reader)
    except FileNotFoundError:
        raise RatingImportError(f"{csv_path}: file not found") from None
    rows = []
    for n, r in enumerate(raw, start=1):
        try:
            score = float(r["score"])
        except ValueError:
            raise RatingImportError(f"{csv_path} row {n}: score {r['score']!r} is not a number") from None
        try:
            when = dt.datetime.fromisoformat(r["time"])
        except ValueError:
            raise RatingImportError(f"{csv_path} row {n}: time {r['time']!r} is not ISO 8601") from None
        when = when if when.tzinfo else when.replace(tzinfo=dt.UTC)
        rows.append({"rater_id": r["rater_id"], "clip_id": r["clip_id"], "axis": r["axis"], "score": score, "time": when, "source": source})
    return append_ratings(root, rows, where=str(csv_path))
