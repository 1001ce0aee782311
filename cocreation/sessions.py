"""Session files (YAML/JSON): semantic (intent + seed motif) and concerto (a line to accompany)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import yaml

from cocreation.anchors.styles import STYLES
from infra.config_loading import ConfigError, build_config
from pipeline.music.pitch import note_to_midi

SESSIONS_DIR = Path(__file__).parent / "session_sets"
KINDS = ("semantic", "concerto")


@dataclass(frozen=True)
class Session:
    """One co-creation session: id, kind (semantic | concerto), the instruction, the intended style (the
    listeners' brief), the human's seed notes and durations (beats), the tempo, the scene's occluded and
    ringing tubes, the instruction as speech."""

    id: str
    kind: str  # semantic | concerto
    instruction: str  # what the human says (the planners' input)
    intended_style: str  # what the human meant (the listeners' brief; never shown to planners)
    seed_notes: tuple[str, ...]
    seed_beats: tuple[float, ...]  # durations, beats
    tempo_bpm: float | None = None  # None: the planner chooses
    occluded: tuple[str, ...] = ()
    vibrating: tuple[str, ...] = ()
    instruction_audio: str | None = None  # the instruction as speech (WAV/FLAC; relative to the session file): planners get its transcript

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ConfigError(f"session {self.id!r}: kind must be one of {KINDS}, got {self.kind!r}")
        if self.intended_style not in STYLES:
            raise ConfigError(f"session {self.id!r}: intended_style must be one of {sorted(STYLES)}, got {self.intended_style!r}")
        if not self.seed_notes or len(self.seed_notes) != len(self.seed_beats):
            raise ConfigError(f"session {self.id!r}: seed_notes and seed_beats must be non-empty and of equal length")
        for n in (*self.seed_notes, *self.occluded, *self.vibrating):
            try:
                note_to_midi(n)
            except ValueError as exc:
                raise ConfigError(f"session {self.id!r}: {exc}") from None


@dataclass(frozen=True)
class SessionSet:
    """A set of sessions with the seed of their scenes and the lead-in (s) before the human's first note."""

    name: str
    seed: int  # scene of session i: SeedSequence([seed, i])
    sessions: tuple[Session, ...]
    lead_in_s: float = 0.5  # silence before the human's first note

    def __post_init__(self) -> None:
        ids = [s.id for s in self.sessions]
        if not ids or len(set(ids)) != len(ids):
            raise ConfigError(f"session set {self.name!r}: sessions must be non-empty with unique ids, got {ids}")

    def limited(self, per_kind: int | None) -> SessionSet:
        """At most `per_kind` sessions of each kind (smoke runs), file order kept."""
        if per_kind is None:
            return self
        kept = [s for s in self.sessions if [t.kind for t in self.sessions[: self.sessions.index(s) + 1]].count(s.kind) <= per_kind]
        return SessionSet(self.name, self.seed, tuple(kept), self.lead_in_s)


def load_sessions(name_or_path: str | Path) -> SessionSet:
    """A built-in session set by name (`cocreation/session_sets/<name>.yaml`) or a YAML file; errors name the
    file."""
    path = Path(name_or_path)
    if not path.suffix:
        path = SESSIONS_DIR / f"{name_or_path}.yaml"
    if not path.exists():
        raise FileNotFoundError(f"{path}: session file not found (built-in: {sorted(p.stem for p in SESSIONS_DIR.glob('*.yaml'))})")
    try:
        data = json.loads(path.read_text()) if path.suffix == ".json" else yaml.safe_load(path.read_text())
        sessions = build_config(SessionSet, data)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: not valid {path.suffix[1:].upper()} ({exc})") from None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return _resolve_audio(sessions, path.parent)


def _resolve_audio(sessions: SessionSet, base: Path) -> SessionSet:
    """Session audio paths made absolute (relative ones are read from the session file's folder)."""
    from dataclasses import replace

    resolved = []
    for s in sessions.sessions:
        if s.instruction_audio is not None:
            audio = Path(s.instruction_audio) if Path(s.instruction_audio).is_absolute() else base / s.instruction_audio
            if not audio.is_file():
                raise ConfigError(f"session {s.id!r}: instruction_audio {audio} not found")
            s = replace(s, instruction_audio=str(audio))
        resolved.append(s)
    return replace(sessions, sessions=tuple(resolved))
