"""MIDI export of the human seed followed by the robot response (pretty_midi)."""

from __future__ import annotations

from pathlib import Path

from pipeline.atomic import atomic_open
from pipeline.music.pitch import note_to_midi
from pipeline.music.plan import NotePlan

TUBULAR_BELLS = 14  # General MIDI program


def write_midi(path: Path | str, seed: tuple[str, ...], seed_durations: tuple[float, ...], response: NotePlan) -> None:
    """Two instruments: 'human seed' then 'robot response', at the response's tempo."""
    import pretty_midi

    beat = 60.0 / response.tempo_bpm
    midi = pretty_midi.PrettyMIDI(initial_tempo=response.tempo_bpm)
    human = pretty_midi.Instrument(program=TUBULAR_BELLS, name="human seed")
    t = 0.0
    for note, dur in zip(seed, seed_durations):
        human.notes.append(pretty_midi.Note(velocity=80, pitch=note_to_midi(note), start=t * beat, end=(t + dur) * beat))
        t += dur
    robot = pretty_midi.Instrument(program=TUBULAR_BELLS, name="robot response")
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
