"""Create a blinded, randomised rating study and append validated ratings to it.

Layout: `<study>/audio/<clip_id>.<ext>`, `<study>/blind/clips.parquet`,
`<study>/blind/assignments.parquet`, `<study>/ratings.parquet` (rater-facing),
`<study>/key/key.parquet` (clip -> condition) and `<study>/private/` (the raters' secret link
tokens and the rating page's session key). Blinded by construction:

- clip ids and every rater's presentation order come from a secret drawn at creation
  (`secrets`), never from a public seed, so nothing in params recovers which clip is which;
- the served audio is a copy changed inaudibly by a secret of the study, padded to one length
  and one size per group (`cocreation.ratings.served_audio`), written in a secret order with one
  modification time for every file, so neither a hash, a size, a duration nor a file attribute
  names a condition; the unmodified clips the analysis reads are kept in the key;
- the key and the private folder are readable by their owner only;
- a clip's brief holds only what the caller says every condition of its session shares.

Every write is atomic and runs under a lock that holds across processes (`study_lock`), so the
rating page and `copolicy ratings import` can run at once; a rejected import writes nothing.
"""

from __future__ import annotations

import contextlib
import csv
import datetime as dt
import fcntl
import hashlib
import json
import os
import secrets
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from cocreation.ratings.schemas import ASSIGNMENTS, AXES, CLIPS, KEY, RATINGS, SCORE_RANGE
from cocreation.ratings.served_audio import ServedClip, write_served
from infra.atomic import atomic_open, remove_stale_partials

CLIPS_FILE = "blind/clips.parquet"
ASSIGNMENTS_FILE = "blind/assignments.parquet"
RATINGS_FILE = "ratings.parquet"
KEY_FILE = "key/key.parquet"
RATERS_FILE = "private/raters.json"  # rater id -> secret link token
AUDIO_SECRET_FILE = "private/audio_secret"  # the bytes that change the served copies (served_audio)
CREATED_FILE = "private/created.json"  # when the study was built: no rating is older
CLOCK_SKEW_S = 300.0  # a rating may carry a time this far ahead of this machine's clock
LOCK_FILE = ".lock"
CSV_COLUMNS = ("rater_id", "clip_id", "axis", "score", "time")
STUDY_FOLDERS = ("", "audio", "blind", "key", "key/analysis", "private")
PRIVATE_FOLDERS = ("key", "key/analysis", "private")  # mode 0700, their files 0600


class RatingImportError(ValueError):
    """A ratings file was rejected; nothing was written."""


class StudyFileError(ValueError):
    """A file of the study is damaged; the message names it and what to do."""


@dataclass(frozen=True)
class ClipSpec:
    """A clip to present. `brief` is shown to raters with it and must hold only what every
    condition of its session shares; `listener_brief` (kept in the key, never shown) is what a
    computational listener scores against; `axes` are the study design's axes for this clip."""

    source_path: str  # audio file to present; served from a secret copy under the anonymous id (served_audio)
    condition: str
    brief: str = ""
    axes: tuple[str, ...] = AXES
    listener_brief: str = ""
    seed_path: str = ""  # the human's seed phrase, played beside the clip; the same file for every condition of a session
    group: str = ""  # clips of one group (e.g. a session) are served at one length and one file size


def _write(table: pa.Table, path: Path) -> None:
    with atomic_open(path, "wb") as handle:
        pq.write_table(table, handle)


@contextlib.contextmanager
def study_lock(root: Path | str, shared: bool = False) -> Iterator[None]:
    """A lock on the study that holds across processes and threads (flock on `<study>/.lock`, one
    open file each time): every write runs under the exclusive lock, every read of a mutable table
    under the shared one. Not re-entrant: a holder of the exclusive lock reads with `_read_unlocked`."""
    path = Path(root) / LOCK_FILE
    if not Path(root).is_dir():
        raise FileNotFoundError(f"{root}: no study there; create the study first")
    try:
        handle = open(path, "a")  # noqa: SIM115 - closed by the `with` below; a read-only study needs the except
    except OSError:  # a study on read-only storage: nobody can write it, so a reader needs no lock
        if not shared:
            raise
        yield
        return
    with handle:
        fcntl.flock(handle, fcntl.LOCK_SH if shared else fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def remove_study_partials(root: Path | str) -> list[Path]:
    """Temp files left in the study's folders by an interrupted writer (call before serving).
    Under the exclusive lock: every live writer writes its temp file under that lock, so none is mid-write."""
    with study_lock(root):
        return [p for folder in STUDY_FOLDERS if (Path(root) / folder).is_dir() for p in remove_stale_partials(Path(root) / folder)]


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def create_study(
    root: Path | str,
    clips: list[ClipSpec],
    raters: list[str],
    tokens: dict[str, str] | None = None,
    created: dt.datetime | None = None,
) -> dict[str, str]:
    """Every rater rates every clip, each in an independent random order drawn from a secret;
    clip ids are secret random tokens; each clip is served from `audio/<clip_id>.wav` (a secret,
    inaudibly changed copy at its group's length, `served_audio`) and kept unmodified for the analysis
    under `key/analysis/`; each distinct seed phrase is copied once, to `audio/seed-<token><ext>`;
    every served file has one modification time. Requires the same number of clips in every condition and
    design axes for every clip. Returns each rater's secret link token (also in `private/`);
    `tokens` keeps the links of raters of a previous build of the study and `created` its creation
    time (the human ratings it carries over are no older)."""
    root = Path(root)
    _check_design(clips, raters)
    rng = np.random.default_rng(int.from_bytes(secrets.token_bytes(16), "big"))  # the order's secret
    names = _SecretNames.draw(clips)
    stamp = dt.datetime.now(dt.UTC).replace(microsecond=0).timestamp()
    for folder in STUDY_FOLDERS:
        (root / folder).mkdir(parents=True, exist_ok=True)
    for folder in PRIVATE_FOLDERS:
        os.chmod(root / folder, 0o700)
    served = _write_audio(root, clips, names, rng, stamp)
    _write_tables(root, clips, names, served, raters, rng)
    tokens = {rater: (tokens or {}).get(rater) or secrets.token_urlsafe(24) for rater in raters}
    with atomic_open(root / RATERS_FILE, "w") as handle:
        json.dump(tokens, handle, indent=2, sort_keys=True)
    os.chmod(root / RATERS_FILE, 0o600)
    with atomic_open(root / CREATED_FILE, "w") as handle:
        json.dump({"created": (created or dt.datetime.fromtimestamp(stamp, dt.UTC)).isoformat()}, handle)
    for folder in PRIVATE_FOLDERS:
        for path in (root / folder).iterdir():
            if path.is_file():
                os.chmod(path, 0o600)
    return tokens


def _check_design(clips: list[ClipSpec], raters: list[str]) -> None:
    """Every clip's audio (and seed phrase) exists and has design axes; every condition has as
    many clips; the raters are unique and there is at least one."""
    for c in clips:
        if not Path(c.source_path).is_file():
            raise FileNotFoundError(f"{c.source_path}: clip audio not found (condition {c.condition!r})")
        if c.seed_path and not Path(c.seed_path).is_file():
            raise FileNotFoundError(f"{c.seed_path}: seed audio not found (condition {c.condition!r})")
        if not c.axes or any(a not in AXES for a in c.axes):
            raise ValueError(f"{c.source_path}: axes {list(c.axes)} must be a non-empty subset of {list(AXES)}")
    per_condition = Counter(c.condition for c in clips)
    if len(set(per_condition.values())) > 1:
        raise ValueError(f"every condition needs the same number of clips, got {dict(per_condition)}")
    if len(set(raters)) != len(raters) or not raters:
        raise ValueError(f"raters must be unique and non-empty, got {raters}")


@dataclass(frozen=True)
class _SecretNames:
    """Secret random names, index-aligned with the clips: each clip's id, its served file
    (`audio/<id>.wav`) and its analysis copy (`key/analysis/<token><ext>`); one served copy per
    distinct seed phrase (`audio/seed-<token><ext>`, by source path)."""

    ids: list[str]
    audio: list[str]
    analysis: list[str]
    seeds: dict[str, str]

    @classmethod
    def draw(cls, clips: list[ClipSpec]) -> _SecretNames:
        ids = [f"clip-{secrets.token_hex(8)}" for _ in clips]
        return cls(
            ids,
            [f"audio/{i}.wav" for i in ids],
            [f"key/analysis/{secrets.token_hex(8)}{Path(c.source_path).suffix}" for c in clips],
            {path: f"audio/seed-{secrets.token_hex(8)}{Path(path).suffix}" for path in sorted({c.seed_path for c in clips} - {""})},
        )


def _write_audio(root: Path, clips: list[ClipSpec], names: _SecretNames, rng: np.random.Generator, stamp: float) -> dict[Path, float]:
    """The served clips (a secret, inaudibly changed copy each, written in a secret order), the
    unmodified analysis copies and the seed phrases, every served file given the modification
    time `stamp`. Returns each served file's duration (s)."""
    audio_secret = secrets.token_bytes(32)
    with atomic_open(root / AUDIO_SECRET_FILE, "wb") as handle:
        handle.write(audio_secret)
    write_order = rng.permutation(len(clips))  # inode numbers and change times follow no condition
    served = write_served(
        [ServedClip(Path(c.source_path), root / rel, c.group, names.ids[i]) for i, (c, rel) in enumerate(zip(clips, names.audio))],
        audio_secret,
        write_order,
    )
    for i in rng.permutation(len(clips)):
        with atomic_open(root / names.analysis[i], "wb") as handle:
            handle.write(Path(clips[i].source_path).read_bytes())
    for source, rel in names.seeds.items():
        with atomic_open(root / rel, "wb") as handle:
            handle.write(Path(source).read_bytes())
    for rel in [names.audio[i] for i in write_order] + list(names.seeds.values()):
        os.utime(root / rel, (stamp, stamp))  # every file the same time (no order by mtime), touched in the secret order
    return served


def _write_tables(
    root: Path, clips: list[ClipSpec], names: _SecretNames, served: dict[Path, float], raters: list[str], rng: np.random.Generator
) -> None:
    """The clip table and the key (both in one secret row order), each rater's assignments (an
    independent secret order each) and the empty ratings table."""
    shuffled = rng.permutation(len(clips))  # the clip table's row order carries no condition either
    clip_rows = [
        {
            "clip_id": names.ids[i],
            "audio_path": names.audio[i],
            "duration_s": served[root / names.audio[i]],
            "brief": clips[i].brief,
            "axes": list(clips[i].axes),
            "seed_audio_path": names.seeds.get(clips[i].seed_path),
        }
        for i in shuffled
    ]
    _write(pa.Table.from_pylist(clip_rows, schema=CLIPS), root / CLIPS_FILE)
    key_rows = [
        {
            "clip_id": names.ids[i],
            "condition": c.condition,
            "listener_brief": c.listener_brief,
            "source_sha256": _sha256(Path(c.source_path)),
            "analysis_path": names.analysis[i],
        }
        for i, c in enumerate(clips)
    ]
    _write(pa.Table.from_pylist([key_rows[i] for i in shuffled], schema=KEY), root / KEY_FILE)
    rows = []
    for rater in raters:
        for position, i in enumerate(rng.permutation(len(clips))):
            rows.append({"rater_id": rater, "clip_id": names.ids[i], "position": position})
    _write(pa.Table.from_pylist(rows, schema=ASSIGNMENTS), root / ASSIGNMENTS_FILE)
    _write(RATINGS.empty_table(), root / RATINGS_FILE)


def study_created(root: Path | str) -> dt.datetime:
    """When the study was built (`private/created.json`; a study built before that file existed:
    its clip table's modification time)."""
    path = Path(root) / CREATED_FILE
    try:
        return dt.datetime.fromisoformat(json.loads(path.read_text())["created"])
    except FileNotFoundError:
        return dt.datetime.fromtimestamp((Path(root) / CLIPS_FILE).stat().st_mtime, dt.UTC).replace(microsecond=0)
    except (ValueError, KeyError, TypeError) as exc:
        raise StudyFileError(f'{path}: damaged ({exc}); expected {{"created": <ISO 8601 time>}}') from None


def _time_in_life(label: str, when, created: dt.datetime | None) -> dt.datetime:
    """`when` as an aware UTC datetime; between the study's creation and now (+ clock skew) unless
    `created` is None (the computational panel's rows carry a fixed synthetic time: determinism)."""
    if not isinstance(when, dt.datetime):
        raise RatingImportError(f"{label}: time {when!r} is not a date and time")
    try:
        utc = (when if when.tzinfo else when.replace(tzinfo=dt.UTC)).astimezone(dt.UTC)
    except (OverflowError, ValueError):
        raise RatingImportError(f"{label}: time {when.isoformat()!r} is outside the calendar once in UTC") from None
    now = dt.datetime.now(dt.UTC)
    if created is not None and not created <= utc <= now + dt.timedelta(seconds=CLOCK_SKEW_S):
        raise RatingImportError(
            f"{label}: time {when.isoformat()!r} is outside the study's life ({created.isoformat()} to now, {now.isoformat(timespec='seconds')})"
        )
    return utc


def rater_tokens(root: Path | str) -> dict[str, str]:
    """Rater id -> secret link token (`private/raters.json`)."""
    path = Path(root) / RATERS_FILE
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: missing; the study has no rater links (create it with `create_study`)") from None


def read_table(root: Path | str, name: str) -> pa.Table:
    """The study table `name`, read whole under the study's shared lock."""
    with study_lock(root, shared=True):
        return _read_unlocked(Path(root) / name)


def _read_unlocked(path: Path) -> pa.Table:
    """One read of the file's bytes, then parsing from memory: a writer replacing the file
    (atomic rename) never meets a reader half-way through it."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: missing; create the study first") from None
    return pq.read_table(pa.BufferReader(data), use_threads=False)  # small tables; no thread pool left running at exit


def append_ratings(root: Path | str, rows: list[dict], where: str = "ratings") -> int:
    """Validate `rows` (rater_id, clip_id, axis, score, time: datetime, source) against the study
    and append them, under the study's lock. Raises RatingImportError naming the row and field;
    writes nothing on error. A clip takes only its own design axes; a human rating's time lies
    between the study's creation and now."""
    root = Path(root)
    rows = list(rows)
    clip_axes = {c["clip_id"]: tuple(c["axes"]) for c in read_table(root, CLIPS_FILE).select(["clip_id", "axes"]).to_pylist()}
    assignments = read_table(root, ASSIGNMENTS_FILE).to_pylist()
    raters = {a["rater_id"] for a in assignments}
    assigned = {(a["rater_id"], a["clip_id"]) for a in assignments}
    created = study_created(root)
    with study_lock(root):
        existing = _read_unlocked(root / RATINGS_FILE)
        seen = {(r["rater_id"], r["clip_id"], r["axis"]) for r in existing.select(["rater_id", "clip_id", "axis"]).to_pylist()}
        for n, row in enumerate(rows, start=1):
            label = f"{where} row {n}"
            if row["clip_id"] not in clip_axes:
                raise RatingImportError(f"{label}: clip_id {row['clip_id']!r} is not a clip of this study")
            if row["rater_id"] not in raters:
                raise RatingImportError(f"{label}: rater_id {row['rater_id']!r} is not a rater of this study")
            if (row["rater_id"], row["clip_id"]) not in assigned:
                raise RatingImportError(f"{label}: clip {row['clip_id']!r} is not assigned to rater {row['rater_id']!r}")
            if row["axis"] not in clip_axes[row["clip_id"]]:
                raise RatingImportError(f"{label}: axis {row['axis']!r} is not one of this clip's axes {list(clip_axes[row['clip_id']])}")
            score = row["score"]
            if (
                not isinstance(score, (int, float))
                or isinstance(score, bool)
                or not np.isfinite(score)
                or not SCORE_RANGE[0] <= score <= SCORE_RANGE[1]
            ):
                raise RatingImportError(f"{label}: score {score!r} is outside {list(SCORE_RANGE)}")
            row = {**row, "time": _time_in_life(label, row.get("time"), created if row.get("source") == "human" else None)}
            rows[n - 1] = row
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
    except IsADirectoryError:
        raise RatingImportError(f"{csv_path}: is a folder; expected a CSV file") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise RatingImportError(f"{csv_path}: not a readable CSV ({exc})") from None
    rows = []
    for n, r in enumerate(raw, start=1):
        if None in r or any(r[c] is None for c in CSV_COLUMNS):
            fields = len(reader.fieldnames) + len(r.get(None) or []) - sum(v is None for v in r.values())
            raise RatingImportError(f"{csv_path} row {n}: {fields} fields; expected one per column {list(reader.fieldnames)}")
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
