"""What the listeners hear of a clean performance: the panel's hearing recall by musical context.

The expert-consistency check compares a policy's and the scripted expert's clean performances of
the same plan; it means something only if the listeners hear those notes, and hear them alike.
Each note a performer struck is put in one context, first match wins:

- ``unison``: the briefed human part has the same note within `UNISON_S`: the panel's hearing
  gives every such heard note to the human; the ringing-subtraction hearing lets the human note
  take one, so the robot's is heard when it is an onset of its own (about 40 ms or more after the
  human's; `listeners.Hearing`, E-053);
- ``collision``: a human note of another pitch within `COLLISION_S`: often one onset for two
  strikes, the later heard by the step in its note's new sound (`pipeline.music.strikes.Step`, E-061);
- ``re-strike``: the same tube sounded (by either player) less than `RINGING_S` before: the tube
  still rings, so the strike only adds to (or, out of phase, takes from) its partials;
- ``free``: none of these.

A note counts as heard when the listener's robot part has that note within `HEARD_S` of it (E-049);
a heard note counts as heard-not-struck when nothing sounded that note within `HEARD_S` of it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

CONTEXTS = ("free", "re-strike", "collision", "unison")
UNISON_S = 0.15
COLLISION_S = 0.12
RINGING_S = 1.0
HEARD_S = 0.12

Note = tuple[float, str]  # (time s, note name)


def note_context(index: int, struck: Sequence[Note], human: Sequence[Note]) -> str:
    """The context (one of `CONTEXTS`) of `struck[index]` among the performer's earlier notes and the human part."""
    t, note = struck[index]
    if any(abs(t - u) <= UNISON_S and h == note for u, h in human):
        return "unison"
    if any(abs(t - u) <= COLLISION_S and h != note for u, h in human):
        return "collision"
    earlier = list(struck[:index]) + [(u, h) for u, h in human if u < t]
    if any(0.0 < t - u < RINGING_S and h == note for u, h in earlier):
        return "re-strike"
    return "free"


def heard_by_context(struck: Sequence[Note], heard: Sequence[Note], human: Sequence[Note]) -> dict[str, tuple[int, int]]:
    """Context -> (notes heard, notes struck) for one clip."""
    out = dict.fromkeys(CONTEXTS, (0, 0))
    for i, (t, note) in enumerate(struck):
        context = note_context(i, struck, human)
        ok = any(abs(t - u) <= HEARD_S and h == note for u, h in heard)
        a, b = out[context]
        out[context] = (a + ok, b + 1)
    return out


def heard_not_struck(heard: Sequence[Note], sounded: Sequence[Note]) -> int:
    """Heard notes with nothing sounding that note within `HEARD_S` of them (`sounded`: every strike or clink)."""
    return sum(not any(abs(t - u) <= HEARD_S and n == p for u, p in sounded) for t, n in heard)


def hearing_table(clips: Iterable[tuple[str, dict[str, tuple[int, int]], int]]) -> list[dict]:
    """Per performer, from (performer, `heard_by_context`, `heard_not_struck`) of each of its clean
    clips: the clip count, the overall recall, per context heard / struck, the heard notes
    nobody struck, and `contexts` (the context keys in table order, so that a reader of the
    summary needs no import of this module). Performers in first-seen order."""
    rows: dict[str, dict] = {}
    for performer, counts, unstruck in clips:
        row = rows.setdefault(performer, {"performer": performer, "clips": 0, "heard_not_struck": 0, **{c: [0, 0] for c in CONTEXTS}})
        row["clips"] += 1
        row["heard_not_struck"] += unstruck
        for context, (a, b) in counts.items():
            row[context][0] += a
            row[context][1] += b
    out = []
    for row in rows.values():
        heard, struck = sum(row[c][0] for c in CONTEXTS), sum(row[c][1] for c in CONTEXTS)
        out.append(
            {
                **row,
                **{c: tuple(row[c]) for c in CONTEXTS},
                "contexts": list(CONTEXTS),
                "heard": heard,
                "struck": struck,
                "recall": heard / struck if struck else None,
            }
        )
    return out
