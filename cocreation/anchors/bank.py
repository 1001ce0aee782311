"""Build, store, load and query the semantic anchor bank.

On disk (`datasets/anchors/`): `anchors.parquet` (one row per anchor), `embeddings.npy`
(N, 384) float32 unit vectors of each anchor's retrieval text, `scores/<anchor_id>.png`, and
`bank.json` (counts, sources, model) and `embedder/` (the sentence model as ONNX for ONNX Runtime,
`cocreation.anchors.embedding.OnnxEmbedder`: the bank's embeddings and its queries both come from
it, and a query does not import torch). Retrieval is cosine similarity plus explicit tempo and
metre terms, since sentence embeddings are weak on numbers and metre words.
"""

from __future__ import annotations

import json
import math
import re
import time
import unicodedata
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from tqdm import tqdm

from cocreation.anchors.config import AnchorConfig
from cocreation.anchors.corpus import Phrase, iter_tunes, read_phrase
from cocreation.anchors.embedding import DIM, MODEL_NAME, OnnxEmbedder, embed, export_embedder
from cocreation.anchors.fit import names, playability, transpose_onto
from cocreation.anchors.score_image import render_score
from cocreation.anchors.styles import HANDMADE_MOTIFS, STYLES, style_for
from infra.atomic import atomic_open, atomic_write_json
from infra.outputs import own_output
from pipeline.music.pitch import note_to_midi
from pipeline.music.structured_plan import StructuredPlan

BANK_FORMAT = "copolicy-anchors/1"
EMBEDDER_DIR = "embedder"  # the ONNX sentence model inside a bank (cocreation.anchors.embedding.OnnxEmbedder)
TEMPO_WORDS = {
    "slow": 66,
    "adagio": 66,
    "andante": 76,
    "calm": 70,
    "moderate": 100,
    "medium": 100,
    "allegro": 124,
    "fast": 140,
    "quick": 140,
    "presto": 156,
    "lively": 132,
}


@dataclass(frozen=True)
class Anchor:
    """One semantic anchor: a corpus phrase fitted to the instrument, with its source, title, style, tempo (bpm),
    metre, key, notes and durations (quarter lengths), retrieval descriptor, annotation, playability and the
    plan it should yield."""

    anchor_id: str
    source: str
    title: str
    style: str
    tempo_bpm: float
    meter: str
    key: str
    seed_notes: tuple[str, ...]
    seed_durations_ql: tuple[float, ...]
    descriptor: str
    annotation: str
    playability_tags: tuple[str, ...]
    playable: bool
    expected_plan: dict = field(hash=False)

    @property
    def retrieval_text(self) -> str:
        """What is embedded: the descriptor only; appending the technical annotation dilutes the
        style words (measured: 'joyful' then retrieved sad anchors first)."""
        return self.descriptor


def _contour(midi: tuple[int, ...]) -> str:
    steps = np.sign(np.diff(midi))
    ups, downs = int((steps > 0).sum()), int((steps < 0).sum())
    peak = int(np.argmax(midi))
    if 0 < peak < len(midi) - 1 and ups and downs:
        return "arch"
    return "rising" if ups > downs else "falling" if downs > ups else "level"


def _annotation(notes: tuple[str, ...], durations: tuple[float, ...], meter: str) -> str:
    midi = tuple(note_to_midi(n) for n in notes)
    leaps = np.abs(np.diff(midi))
    motion = "stepwise" if leaps.max() <= 2 else f"leaps up to {int(leaps.max())} semitones"
    rhythm = (
        "dotted rhythm" if any(d in (0.75, 1.5, 3.0) for d in durations) else "even rhythm" if len(set(durations)) == 1 else "mixed rhythm"
    )
    degrees = "1234567"
    return (
        f"{len(notes)} notes in {meter}, {_contour(midi)} contour, {motion}, {rhythm}, "
        f"starts on degree {degrees['CDEFGAB'.index(notes[0][0])]} and ends on degree {degrees['CDEFGAB'.index(notes[-1][0])]}"
    )


_PC_NAMES = ("C", "C#", "D", "Eb", "E", "F", "F#", "G", "Ab", "A", "Bb", "B")


def key_name(tonic_pc: int, mode: str) -> str:
    """e.g. (9, 'minor') -> 'A minor'."""
    return f"{_PC_NAMES[tonic_pc % 12]} {'minor' if mode == 'aeolian' else mode}"


def ascii_text(text: str) -> str:
    """OpenCV's Hershey fonts are ASCII-only: 'Königskinner' -> 'Konigskinner'."""
    return unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()


def make_anchor(
    index: int,
    source: str,
    title: str,
    style: str,
    key: str,
    meter: str,
    notes: tuple[str, ...],
    durations: tuple[float, ...],
    instrument: tuple[str, ...],
    config: AnchorConfig,
    rng: np.random.Generator,
) -> Anchor:
    """The anchor `index` of a phrase: its tempo drawn from the style's range with `rng`, its playability on
    `instrument` and its retrieval descriptor."""
    st = STYLES[style]
    tempo = float(rng.integers(st.tempo_bpm[0], st.tempo_bpm[1] + 1))
    play = playability(notes, durations, tempo, instrument, config.tempo_limit_bpm)
    descriptor = f"{style}, {st.words}, {st.tempo_marking} {int(tempo)} bpm, {meter} metre, {key}"
    plan = StructuredPlan(
        intent="create",
        style=style,
        tempo_bpm=tempo,
        meter=meter,
        key=key,
        human_seed=notes,
        robot_role=st.robot_role,
        available_notes=tuple(instrument),
        max_latency_ms=config.max_latency_ms,
        hand_assignment="alternate",
        dynamics=st.dynamics,
    )
    return Anchor(
        f"a{index:04d}",
        source,
        title,
        style,
        tempo,
        meter,
        key,
        notes,
        durations,
        descriptor,
        _annotation(notes, durations, meter),
        tuple(play.tags()),
        play.playable,
        plan.to_dict(),
    )


def _accept_phrase(phrase: Phrase, instrument: tuple[str, ...]) -> tuple[str, str, tuple[str, ...]] | None:
    """(style, key after transposition, fitted notes), shortening a phrase that spans more than the rack."""
    for length in range(len(phrase.midi), 3, -1):
        fitted = transpose_onto(phrase.midi[:length], instrument)
        if fitted is not None:
            leaps = np.abs(np.diff(fitted))
            style = style_for(phrase.rhythm, phrase.mode, int(leaps.max()), bool((leaps == 6).any()))
            return style, key_name(phrase.tonic_pc + fitted[0] - phrase.midi[0], phrase.mode), names(fitted)
    return None


def build_anchors(instrument: tuple[str, ...], config: AnchorConfig, progress: bool = True) -> tuple[list[Anchor], dict]:
    """Draw corpus phrases with an equal quota per style; fill shortfalls with hand-made motifs."""
    rng = np.random.default_rng(config.seed)
    tunes = iter_tunes()
    by_collection: dict[str, list] = {}
    for tune in tunes:
        by_collection.setdefault(tune.collection, []).append(tune)
    queues = [[c[i] for i in rng.permutation(len(c))] for c in by_collection.values()]
    order = [q[i] for i in range(max(map(len, queues))) for q in queues if i < len(q)]  # alternate collections
    quota = {s: math.ceil(config.count / len(STYLES)) for s in STYLES}
    picked: dict[str, list] = {s: [] for s in STYLES}
    read = 0
    bar = tqdm(total=config.count, desc="anchors", unit="anchor", disable=not progress)
    for tune in order:
        if read >= config.max_tunes_read or all(len(picked[s]) >= quota[s] for s in STYLES):
            break
        read += 1
        phrase = read_phrase(tune)
        accepted = _accept_phrase(phrase, instrument) if phrase is not None else None
        if accepted is None or len(picked[accepted[0]]) >= quota[accepted[0]]:
            continue
        style, key, notes = accepted
        picked[style].append((phrase.source, phrase.title, key, phrase.meter, notes, phrase.durations_ql[: len(notes)]))
        bar.update()
    bar.close()
    handmade = 0
    for style in STYLES:
        motifs = [m for m in HANDMADE_MOTIFS.get(style, ()) if all(n in instrument for n, _ in m)]
        k = 0
        while len(picked[style]) < quota[style] and motifs and handmade < config.handmade_share_max * config.count:
            motif = motifs[k % len(motifs)]
            key = "A minor" if style in ("sad", "dramatic") else "D dorian" if style == "mysterious" else "C major"
            picked[style].append(
                (
                    f"handmade/{style}#{k}",
                    f"hand-made {style} motif {k}",
                    key,
                    "4/4",
                    tuple(n for n, _ in motif),
                    tuple(d for _, d in motif),
                )
            )
            k += 1
            handmade += 1
    rows = [(style, item) for style in STYLES for item in picked[style]]
    rows = rows[: config.count] if len(rows) > config.count else rows
    anchors = [
        make_anchor(i, src, title, style, key, meter, notes, durs, instrument, config, rng)
        for i, (style, (src, title, key, meter, notes, durs)) in enumerate(rows)
    ]
    stats = {
        "tunes_read": read,
        "handmade": sum(a.source.startswith("handmade/") for a in anchors),
        "styles": dict(Counter(a.style for a in anchors)),
    }
    return anchors, stats


def write_bank(anchors: list[Anchor], stats: dict, out: Path | str, instrument: tuple[str, ...], force: bool = False) -> None:
    """Write the bank into `out` (owned, replaced atomically): one score image per anchor, `anchors.parquet`, the
    text embeddings and `bank.json` with `stats`."""
    out = own_output(out, "anchors", force=force)
    (out / "scores").mkdir(parents=True, exist_ok=True)
    for a in anchors:
        image = render_score(
            a.seed_notes, a.seed_durations_ql, a.meter, ascii_text(f"{a.anchor_id} {a.style}, {int(a.tempo_bpm)} bpm, {a.key} - {a.title}")
        )
        ok, buf = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        with atomic_open(out / "scores" / f"{a.anchor_id}.png", "wb") as handle:
            handle.write(buf.tobytes())
    embedder_error = export_embedder(out / EMBEDDER_DIR)
    vectors = OnnxEmbedder(out / EMBEDDER_DIR)([a.retrieval_text for a in anchors])
    with atomic_open(out / "embeddings.npy", "wb") as handle:
        np.save(handle, vectors)
    rows = [
        {
            "anchor_id": a.anchor_id,
            "source": a.source,
            "title": a.title,
            "style": a.style,
            "tempo_bpm": a.tempo_bpm,
            "meter": a.meter,
            "key": a.key,
            "seed_notes": list(a.seed_notes),
            "seed_durations_ql": list(a.seed_durations_ql),
            "descriptor": a.descriptor,
            "annotation": a.annotation,
            "playability_tags": list(a.playability_tags),
            "playable": a.playable,
            "expected_plan": json.dumps(a.expected_plan, sort_keys=True),
            "score_image": f"scores/{a.anchor_id}.png",
        }
        for a in anchors
    ]
    with atomic_open(out / "anchors.parquet", "wb") as handle:
        pq.write_table(pa.Table.from_pylist(rows), handle)
    atomic_write_json(
        out / "bank.json",
        {
            "format": BANK_FORMAT,
            "count": len(anchors),
            "instrument": list(instrument),
            "embedding_model": MODEL_NAME,
            "embedding_dim": DIM,
            "embedder": {"dir": EMBEDDER_DIR, "runtime": "onnxruntime", "max_abs_error_vs_torch": embedder_error},
            **stats,
        },
    )


@dataclass
class AnchorBank:
    """A loaded anchor bank: its rows, their unit text embeddings (N, 384), the retrieval config and the embedder
    of its queries."""

    rows: list[dict]
    embeddings: np.ndarray  # (N, 384)
    config: AnchorConfig
    embedder: Callable[[list[str]], np.ndarray] = embed  # texts -> (n, 384) unit vectors; the bank's own ONNX one when it has it

    @classmethod
    def load(cls, root: Path | str, config: AnchorConfig = AnchorConfig()) -> AnchorBank:
        """The bank written at `root`; errors name the file that is missing or unreadable."""
        root = Path(root)
        try:
            meta = json.loads((root / "bank.json").read_text())
            rows = pq.read_table(root / "anchors.parquet").to_pylist()
            embeddings = np.load(root / "embeddings.npy")
        except FileNotFoundError as exc:
            raise FileNotFoundError(f"{root}: not an anchor bank ({exc.filename} missing); run `copolicy anchors build`") from None
        except (ValueError, OSError, json.JSONDecodeError) as exc:  # numpy / parquet / json errors of a damaged file
            raise ValueError(
                f"{root}: a file of the anchor bank is damaged ({type(exc).__name__}: {exc}); rebuild it with `copolicy anchors build`"
            ) from None
        if meta.get("format") != BANK_FORMAT or embeddings.shape != (len(rows), DIM):
            raise ValueError(
                f"{root}: bank.json format {meta.get('format')!r} / embeddings {embeddings.shape} do not match {len(rows)} anchors"
            )
        return cls(rows, embeddings, config, OnnxEmbedder(root / EMBEDDER_DIR) if (root / EMBEDDER_DIR).is_dir() else embed)

    def query(self, text: str, k: int = 3, tempo_bpm: float | None = None, meter: str | None = None) -> list[tuple[float, dict]]:
        """Top-k anchors by cosine similarity plus explicit tempo/metre agreement (parsed from
        `text` when not given: numbers with 'bpm', tempo words, 'N/M' or 'waltz')."""
        tempo_bpm = tempo_bpm if tempo_bpm is not None else parse_tempo(text)
        meter = meter if meter is not None else parse_meter(text)
        scores = self.embeddings @ self.embedder([text])[0]
        if tempo_bpm is not None:
            tempos = np.array([r["tempo_bpm"] for r in self.rows])
            scores = scores + self.config.tempo_weight * np.exp(-np.abs(np.log(tempos / tempo_bpm)) / 0.15)
        if meter is not None:
            scores = scores + self.config.meter_weight * np.array([r["meter"] == meter for r in self.rows], dtype=np.float32)
        top = np.argsort(-scores, kind="stable")[:k]
        return [(float(scores[i]), self.rows[i]) for i in top]


def parse_tempo(text: str) -> float | None:
    """The tempo (bpm) an instruction asks for ("at 90 bpm", or an Italian tempo word), None if none."""
    match = re.search(r"(\d{2,3})\s*bpm", text.lower())
    if match:
        return float(match.group(1))
    for word, bpm in TEMPO_WORDS.items():
        if re.search(rf"\b{word}\b", text.lower()):
            return float(bpm)
    return None


def parse_meter(text: str) -> str | None:
    """The metre an instruction names ("3/4", or 3/4 for a waltz), None if none."""
    match = re.search(r"\b(\d{1,2}/\d{1,2})\b", text)
    if match:
        return match.group(1)
    return "3/4" if re.search(r"\bwaltz\b", text.lower()) else None


def build_bank(
    out: Path | str, instrument: tuple[str, ...], config: AnchorConfig = AnchorConfig(), progress: bool = True, force: bool = False
) -> dict:
    """Build the anchor bank for `instrument` into `out`: the anchors, their scores and embeddings; returns the
    build statistics with the count and seconds."""
    start = time.perf_counter()
    anchors, stats = build_anchors(instrument, config, progress)
    write_bank(anchors, stats, out, instrument, force)
    return {**stats, "count": len(anchors), "seconds": time.perf_counter() - start}
