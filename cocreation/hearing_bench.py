"""Clips whose every strike is known: the listeners' hearing measured against the truth.

A study clip's log gives each robot note's time only as planned time + timing error, and says
nothing of extra contacts, so the study's own hearing table (`study.study_hearing`) is a check on
clean performances, not a measurement with exact truth. Here the plans of a session set are
performed as the policies perform them in the study, but by construction: every response note
is one clean strike `lag` after its planned time, the lag drawn per note from `LAG_S` (the
spread of the policies' strikes after their planned time in the default study, E-053), at the
plan's velocity, with the session's human part, its scene's detuning and residual ringing, in
one synthesis (`perform.synthesize_clip`, the study's). The lag is what puts a robot note
20-110 ms after a human note it answers in unison or collides with, and what makes a re-strike
meet the ringing of the earlier strike at a drawn phase.

`hearing(clips, robot_part)` then scores any listener front end (`listeners.robot_part` or
another with its signature) per context (`hearing.CONTEXTS`) and counts the notes it heard that
nobody struck. Every study measures it on its own planned sessions (`summary.json["hearing_known"]`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from cocreation.controls import ControlNote, clean_strikes
from cocreation.hearing import Note, heard_by_context, heard_not_struck, hearing_table
from cocreation.listeners import Brief
from cocreation.perform import human_events, scene_notes, synthesize_clip
from pipeline.music.plan import NotePlan
from pipeline.sim.config import WorldConfig

LAG_S = (0.02, 0.11)  # a robot strike lands this long after its planned time (uniform), E-053


@dataclass(frozen=True)
class KnownClip:
    """A clip and the truth about it: every strike of the robot (time s, note) and of the human."""

    name: str
    audio: np.ndarray  # (n,) float32
    sample_rate: int  # Hz
    brief: Brief
    robot: tuple[Note, ...]
    human: tuple[Note, ...]


def performed_plan(planned, brief: Brief, world: WorldConfig, rng: np.random.Generator, name: str) -> KnownClip:
    """`planned` (a `study.PlannedSession`, its listeners' `brief`) performed with a drawn lag per note (see the module doc)."""
    rack = scene_notes(world, planned.scene)
    response = NotePlan.from_dict(planned.response)
    notes = [ControlNote(response.onset_s(n) + float(rng.uniform(*LAG_S)), n.pitch, n.velocity) for n in response.notes]
    human = human_events(planned.human_notes, list(planned.human_onsets_s), rack)
    audio = synthesize_clip(human + clean_strikes(notes, rack), world, planned.scene, response.lead_in_s, rng)
    return KnownClip(
        name,
        audio,
        world.physics.audio_rate_hz,
        brief,
        tuple(sorted((c.onset_s, c.pitch) for c in notes if c.pitch in rack)),
        tuple(zip(planned.human_onsets_s, planned.human_notes, strict=True)),
    )


def hearing(
    clips: Iterable[KnownClip], robot_part: Callable[[np.ndarray, int, Brief], list[Note]], performer: str = "known strikes"
) -> dict:
    """The `hearing_table` row of `performer` over `clips`, as heard by `robot_part`."""
    rows = []
    for clip in clips:
        heard = robot_part(clip.audio, clip.sample_rate, clip.brief)
        rows.append((performer, heard_by_context(list(clip.robot), heard, list(clip.human)), heard_not_struck(heard, clip.robot)))
    (row,) = hearing_table(rows)
    return row
