"""Opening phrases of real tunes from the corpus that ships with music21 (offline).

Sources (ABC transcriptions): Ryan's Mammoth Collection (1883; reels, jigs, hornpipes,
strathspeys, with rhythm type `R:` and key/mode `K:`) and the Essen Folksong Collection (German
and Chinese folk songs whose `R:` names the song type: Liebeslied, Klage, religiöses Lied,
Soldatenlied, Ballade…). A phrase is the first 4–8 notes of the first full bars, grace notes
dropped, tied notes merged; durations are quarter-note lengths.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

COLLECTIONS = ("ryansMammoth", "essenFolksong")
_MODE_WORDS = {
    "m": "minor",
    "min": "minor",
    "aeo": "minor",
    "dor": "dorian",
    "mix": "mixolydian",
    "lyd": "lydian",
    "phr": "phrygian",
    "loc": "locrian",
    "maj": "major",
    "ion": "major",
    "": "major",
}


@dataclass(frozen=True)
class Tune:
    """One ABC tune: where it comes from and its raw text."""

    source: str  # "<collection>/<file>#<X number>"
    collection: str
    text: str

    @property
    def rhythm(self) -> str:
        """The tune's ABC rhythm field (R:), lower case: its song or dance type."""
        return header(self.text, "R").lower().strip("] ")


@dataclass(frozen=True)
class Phrase:
    """A phrase cut from a corpus tune: its source, collection, title, rhythm, mode and tonic, metre, MIDI notes
    and durations (quarter lengths)."""

    source: str
    collection: str
    title: str
    rhythm: str  # lower-case song/dance type, "" if none
    mode: str  # major, minor, dorian, mixolydian, ...
    tonic_pc: int  # pitch class of the tonic, 0 = C
    meter: str
    midi: tuple[int, ...]
    durations_ql: tuple[float, ...]


_PC = {"C": 0, "D": 2, "E": 4, "F": 5, "G": 7, "A": 9, "B": 11}


def _tonic_from_key_field(key_field: str) -> int | None:
    match = re.match(r"^([A-Ga-g])([#b]?)", key_field)
    if not match:
        return None
    return (_PC[match.group(1).upper()] + {"#": 1, "b": -1, "": 0}[match.group(2)]) % 12


def header(text: str, field: str) -> str:
    """The value of ABC header `field` (e.g. "T", "K") of a tune's text, "" when absent."""
    match = re.search(rf"^{field}:\s*(.*)$", text, flags=re.MULTILINE)
    return match.group(1).strip() if match else ""


def iter_tunes() -> list[Tune]:
    """Every tune of the source collections, in a fixed order (collection, file, X number)."""
    from music21 import corpus

    tunes = []
    for collection in COLLECTIONS:
        for path in sorted(Path(p) for p in corpus.getPaths() if f"/{collection}/" in str(p)):
            text = path.read_text(errors="replace")
            blocks = re.split(r"(?m)^(?=X:)", text)
            for block in blocks:
                if block.startswith("X:"):
                    number = header(block, "X")
                    tunes.append(Tune(f"{collection}/{path.name}#{number}", collection, block))
    return tunes


def _mode_from_key_field(key_field: str) -> str | None:
    match = re.match(r"^[A-Ga-g][#b]?\s*([A-Za-z]*)", key_field)
    if not match:
        return None
    word = match.group(1).lower()
    return _MODE_WORDS.get(word if word in _MODE_WORDS else word[:3])


def _meter(meter_field: str) -> str:
    meter_field = meter_field.strip()
    return {"C": "4/4", "C|": "2/2"}.get(meter_field, meter_field if re.fullmatch(r"\d+/\d+", meter_field) else "4/4")


def read_phrase(tune: Tune, min_notes: int = 4, max_notes: int = 8) -> Phrase | None:
    """The opening phrase of `tune`, or None if it has no usable monophonic opening."""
    from music21 import converter, note

    try:
        score = converter.parse(tune.text, format="abc")
    except Exception:  # malformed ABC in the corpus: not a phrase source
        return None
    part = score.parts[0] if hasattr(score, "parts") and len(score.parts) else score
    measures = list(part.getElementsByClass("Measure"))
    if not measures:
        return None
    bar = measures[0].barDuration.quarterLength
    start = 1 if measures[0].duration.quarterLength < bar and len(measures) > 1 else 0  # skip a pickup
    midi: list[int] = []
    durations: list[float] = []
    for measure in measures[start : start + 3]:
        for element in measure.notesAndRests:
            if element.duration.isGrace:
                continue
            if not isinstance(element, note.Note):
                if len(midi) >= min_notes:
                    break
                continue
            if element.tie is not None and element.tie.type in ("continue", "stop") and durations:
                durations[-1] += float(element.quarterLength)
                continue
            midi.append(int(element.pitch.midi))
            durations.append(float(element.quarterLength))
            if len(midi) == max_notes:
                break
        if len(midi) >= max_notes or (len(midi) >= min_notes and sum(durations) >= bar):
            break
    if len(midi) < min_notes:
        return None
    key_field = header(tune.text, "K")
    mode, tonic = _mode_from_key_field(key_field), _tonic_from_key_field(key_field)
    if mode is None or tonic is None or tune.collection == "essenFolksong":  # Essen K: names no mode: analyse
        try:
            analysed = score.analyze("key")
            mode, tonic = str(analysed.mode), int(analysed.tonic.pitchClass)
        except Exception:
            mode, tonic = "major", 0
    title = header(tune.text, "T") or tune.source
    if tune.collection == "essenFolksong":  # Essen titles carry DOS code page 437 umlauts
        title = "".join(bytes([ord(c)]).decode("cp437") if 0x80 <= ord(c) <= 0xFF else c for c in title)
    return Phrase(
        tune.source, tune.collection, title, tune.rhythm, mode, tonic, _meter(header(tune.text, "M")), tuple(midi), tuple(durations)
    )
