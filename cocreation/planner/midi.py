"""MIDI export of the human seed followed by the robot response (pretty_midi)."""

from __future__ import annotations

from pathlib import Path

from infra.atomic import atomic_open
from pipeline.music.pitch import note_to_midi
from pipeline.music.plan import NotePlan

TUBULAR_BELLS = 14  # General MIDI program
TRACKS = ("human seed", "robot response")  # the two instruments' names: how a file this module wrote is recognised


def check_midi_target(path: Path | str, force: bool = False) -> None:
    """ValueError unless `write_midi` may write `path`: not a folder, and not an existing file
    other than one it wrote before (two tracks named `TRACKS`) unless `force`."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"--midi {path}: is a folder; expected the path of a .mid file to write")
    if path.parent != Path("") and path.parent.exists() and not path.parent.is_dir():
        raise ValueError(f"--midi {path}: {path.parent} is a file, not a folder")
    if path.exists() and not force and not _written_here(path):
        raise ValueError(f"--midi {path}: exists and was not written by `copolicy plan`; choose a new path or pass --force to replace it")


def _written_here(path: Path) -> bool:
    import pretty_midi

    try:
        return tuple(i.name for i in pretty_midi.PrettyMIDI(str(path)).instruments) == TRACKS
    except Exception:  # noqa: BLE001 - anything unreadable is not ours
        return False


def write_midi(path: Path | str, seed: tuple[str, ...], seed_durations: tuple[float, ...], response: NotePlan) -> None:
    """Two instruments: 'human seed' then 'robot response', at the response's tempo."""
    import pretty_midi

    beat = 60.0 / response.tempo_bpm
    midi = pretty_midi.PrettyMIDI(initial_tempo=response.tempo_bpm)
    human = pretty_midi.Instrument(program=TUBULAR_BELLS, name=TRACKS[0])
    t = 0.0
    for note, dur in zip(seed, seed_durations):
        human.notes.append(pretty_midi.Note(velocity=80, pitch=note_to_midi(note), start=t * beat, end=(t + dur) * beat))
        t += dur
    robot = pretty_midi.Instrument(program=TUBULAR_BELLS, name=TRACKS[1])
    for n in response.notes:
        robot.notes.append(
            pretty_midi.Note(
                velocity=int(round(20 + 107 * n.velocity)),
                pitch=note_to_midi(n.pitch),
                start=n.onset_beats * beat,
                end=(n.onset_beats + n.duration_beats) * beat,
            )
        )
    midi.instruments += [human, robot]
    with atomic_open(path, "wb") as handle:
        midi.write(handle)
