"""Constrained musical variation f_plan: N^r = argmax over playable candidates of
alpha·S_sem + beta·S_mus + gamma·S_nov − eta·C_phy.

Candidates come from musical operations on the seed (sequence, inversion, retrograde,
retrograde inversion, augmentation, diminution, neighbour and passing tones) and from
accompaniment patterns on the key's chords (chord-tone harmonisation, arpeggio, ostinato,
syncopated off-beats). Pitches are mapped onto the *available* tubes only (occluded, vibrating
and unreachable ones are never used); candidates faster than the arms can alternate are
dropped, and so are candidates whose contour no longer recognisably relates to the seed
(`motif_similarity` < `min_similarity`), unless the plan asks for an echo.

Scores, each in [0, 1]:
- S_sem: closeness of note density, mean leap, register, contour slope, syncopation and
  dynamic to the style's targets (STYLE_TARGETS).
- S_mus: key-scale membership, chord tones on strong beats, melodic smoothness (own table of
  interval weights), cadence on a tonic/dominant chord tone.
- S_nov: peaks at a normalised edit distance of 0.5 between the seed and the response's first
  len(seed) notes: a copy scores 0, an unrelated line too (and must pass the motif filter).
- C_phy: tube travel per second between consecutive notes of one arm (hands alternate by
  register), normalised by the arms' speed limit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.music.pitch import note_to_midi
from pipeline.music.plan import Note, NotePlan
from pipeline.music.structured_plan import StructuredPlan

DYNAMIC_VELOCITY = {"pp": 0.15, "p": 0.3, "mp": 0.42, "mf": 0.55, "f": 0.7, "ff": 0.85}
# (notes per beat, mean |leap| in scale steps, register 0..1, contour slope steps/note, syncopation share)
STYLE_TARGETS = {
    "joyful": (1.5, 1.5, 0.65, 0.3, 0.1),
    "energetic": (2.0, 1.5, 0.6, 0.2, 0.2),
    "peaceful": (0.5, 1.0, 0.45, 0.0, 0.0),
    "dramatic": (1.0, 2.5, 0.4, -0.2, 0.2),
    "sad": (0.5, 1.0, 0.3, -0.3, 0.0),
    "playful": (1.5, 2.0, 0.6, 0.0, 0.5),
    "solemn": (0.75, 1.0, 0.3, 0.0, 0.0),
    "mysterious": (0.75, 2.5, 0.5, 0.0, 0.25),
}
FEATURE_SCALES = (1.5, 3.0, 1.0, 1.0, 1.0)
MELODIC_WEIGHT = {0: 0.7, 1: 1.0, 2: 0.9, 3: 0.7, 4: 0.6, 5: 0.4, 6: 0.2}  # by interval in scale steps


@dataclass(frozen=True)
class VariationConfig:
    """The variation's weights (alpha S_sem, beta S_mus, gamma S_nov, eta C_phy) and its limits: motif
    similarity, the fastest note rate and one arm's strike cycle (s), the response's bars."""

    alpha: float = 1.0
    beta: float = 1.0
    gamma: float = 0.8
    eta: float = 0.5
    min_similarity: float = 0.5  # recognisable motif: contour LCS ratio under identity/inversion/retrograde
    min_ioi_s: float = 0.23  # fastest note rate two alternating arms sustain (s between onsets)
    min_arm_interval_s: float = 0.45  # one arm's strike cycle: approach + drive + retreat (teleop)
    bars: int = 2  # length of the response in bars


@dataclass(frozen=True)
class Candidate:
    """One candidate response: the operation that made it, steps into the available notes, onsets and durations
    (beats)."""

    operation: str
    steps: tuple[int, ...]  # indices into the available notes
    onsets: tuple[float, ...]  # beats from the response start
    durations: tuple[float, ...]


@dataclass(frozen=True)
class Response:
    """The chosen response N^r: its plan, operation, scores and how many candidates were weighed."""

    plan: NotePlan  # N^r, onsets after the seed
    operation: str
    scores: dict
    candidates_considered: int
    candidates_playable: int

    def to_dict(self) -> dict:
        """The response as JSON values."""
        return {
            "plan": self.plan.to_dict(),
            "operation": self.operation,
            "scores": self.scores,
            "candidates_considered": self.candidates_considered,
            "candidates_playable": self.candidates_playable,
        }


def _beats_per_bar(meter: str) -> float:
    top, bottom = (int(x) for x in meter.split("/"))
    return top * 4.0 / bottom


def _directions(steps: tuple[int, ...]) -> str:
    return "".join("u" if b > a else "d" if b < a else "s" for a, b in zip(steps, steps[1:]))


def _lcs(a: Sequence, b: Sequence) -> int:
    """Length of the longest common subsequence of two sequences (strings, step lists)."""
    table = np.zeros((len(a) + 1, len(b) + 1), dtype=int)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            table[i + 1, j + 1] = table[i, j] + 1 if x == y else max(table[i, j + 1], table[i + 1, j])
    return int(table[-1, -1])


def motif_similarity(seed_steps: tuple[int, ...], response_steps: tuple[int, ...]) -> float:
    """Contour relation: best LCS ratio of up/down/same strings under identity, inversion,
    retrograde and retrograde inversion, relative to the seed's contour length (1 = fully kept)."""
    seed = _directions(seed_steps)
    if not seed:
        return 1.0
    flip = str.maketrans("ud", "du")
    variants = (seed, seed.translate(flip), seed[::-1].translate(flip), seed[::-1])
    resp = _directions(response_steps)
    return max(_lcs(v, resp) for v in variants) / len(seed)


def _edit_distance(a: tuple[int, ...], b: tuple[int, ...]) -> float:
    table = np.arange(len(b) + 1, dtype=float)
    for i, x in enumerate(a, 1):
        prev, table[0] = table.copy(), i
        for j, y in enumerate(b, 1):
            table[j] = min(prev[j] + 1, table[j - 1] + 1, prev[j - 1] + (x != y))
    return float(table[-1]) / max(len(a), len(b), 1)


class Variator:
    """f_plan for one instrument state. `available` ascending pitch names of playable tubes."""

    def __init__(self, plan: StructuredPlan, available: tuple[str, ...], config: VariationConfig = VariationConfig()):
        if not available:
            raise ValueError("no available tubes to plan with")
        self.plan, self.config = plan, config
        self.available = tuple(sorted(available, key=note_to_midi))
        self.midi = np.array([note_to_midi(n) for n in self.available])
        tonic_name, mode = plan.key.split()[0], plan.key.split()[1]
        self.tonic_pc = note_to_midi(tonic_name + "4") % 12
        self.scale = {(self.tonic_pc + s) % 12 for s in ((0, 2, 4, 5, 7, 9, 11) if mode == "major" else (0, 2, 3, 5, 7, 8, 10))}
        third = 4 if mode == "major" else 3
        self.chords = [
            {(self.tonic_pc + r + i) % 12 for i in (0, third if r == 0 else (4 if mode == "major" else 3), 7)} for r in (0, 5, 7)
        ]  # I, IV, V
        self.bar = _beats_per_bar(plan.meter)

    def snap(self, midi: int) -> int:
        """Index of the available tube nearest in pitch (ties: lower)."""
        return int(np.argmin(np.abs(self.midi - midi) + 1e-3 * np.arange(len(self.midi))))

    # ---------------------------------------------------------------- candidates
    def candidates(self, seed: tuple[str, ...], seed_durations: tuple[float, ...]) -> list[Candidate]:
        """Every candidate from `seed` (notes, durations in beats): the seed's variations and the accompaniment
        patterns, on the available notes."""
        base = tuple(self.snap(note_to_midi(n)) for n in seed)
        durs = tuple(float(d) for d in seed_durations)
        n = len(self.available)
        span = self.bar * self.config.bars

        def clip(steps):
            return tuple(int(np.clip(s, 0, n - 1)) for s in steps)

        def times(d):
            onsets = tuple(float(x) for x in np.concatenate([[0.0], np.cumsum(d)[:-1]]))
            return onsets, tuple(d)

        melodic = {
            "sequence_up": clip(s + 1 for s in base),
            "sequence_down": clip(s - 1 for s in base),
            "sequence_up2": clip(s + 2 for s in base),
            "inversion": clip(2 * base[0] - s for s in base),
            "retrograde": base[::-1],
            "retrograde_inversion": clip(2 * base[-1] - s for s in base[::-1]),
        }
        out: list[Candidate] = []
        for name, steps in melodic.items():
            for rhythm, factor in (("", 1.0), ("+augmentation", 2.0), ("+diminution", 0.5)):
                d = tuple(x * factor for x in durs)
                out.append(Candidate(name + rhythm, steps, *times(d)))
                out.append(Candidate(name + rhythm + "+extended", steps + clip(s + 1 for s in steps), *times(d + d)))
            neighbours = tuple(s for step in steps for s in (step, clip([step + 1])[0]))
            out.append(Candidate(name + "+neighbour_tones", neighbours, *times(tuple(x / 2 for x in durs for _ in range(2)))))
            passing, pd = [], []
            for a, b, d in zip(steps, steps[1:] + (steps[-1],), durs):
                passing.append(a)
                if abs(b - a) == 2:
                    passing.append((a + b) // 2)
                    pd += [d / 2, d / 2]
                else:
                    pd.append(d)
            out.append(Candidate(name + "+passing_tones", tuple(passing), *times(tuple(pd))))
        chord_steps = [sorted({self.snap(m) for m in self.midi if m % 12 in chord}) for chord in self.chords]
        progression = [chord_steps[i % 3] for i in (0, 1, 2, 0)]
        beats = int(span)
        arpeggio = tuple(c[k % len(c)] for c in progression for k in range(int(self.bar * 2 / len(progression) * self.config.bars)) if c)
        if arpeggio:
            out.append(Candidate("arpeggio", arpeggio, tuple(0.5 * i for i in range(len(arpeggio))), (0.5,) * len(arpeggio)))
        if chord_steps[0]:
            harm = tuple(min(chord_steps[0], key=lambda c: abs(c - s)) for s in base)
            out.append(Candidate("chord_tone_harmonisation", harm, *times(durs)))
        cell = (base[0], clip([base[0] + 2])[0])
        out.append(
            Candidate(
                "ostinato", tuple(cell[i % 2] for i in range(beats * 2)), tuple(0.5 * i for i in range(beats * 2)), (0.5,) * (beats * 2)
            )
        )
        offbeat = tuple(base[i % len(base)] for i in range(beats))
        out.append(Candidate("syncopated_offbeats", offbeat, tuple(i + 0.5 for i in range(beats)), (0.5,) * beats))
        # keep the response within its bars
        return [self._fit(c, span) for c in out if c.steps]

    @staticmethod
    def _fit(c: Candidate, span: float) -> Candidate:
        keep = [i for i, t in enumerate(c.onsets) if t < span - 1e-9]
        return Candidate(
            c.operation,
            tuple(c.steps[i] for i in keep),
            tuple(c.onsets[i] for i in keep),
            tuple(min(c.durations[i], span - c.onsets[i]) for i in keep),
        )

    # ---------------------------------------------------------------- scores
    def _features(self, c: Candidate) -> tuple[float, ...]:
        span = c.onsets[-1] + c.durations[-1]
        leaps = np.abs(np.diff(c.steps)) if len(c.steps) > 1 else np.zeros(1)
        slope = float(np.polyfit(np.arange(len(c.steps)), c.steps, 1)[0]) if len(c.steps) > 1 else 0.0
        synco = float(np.mean([(t % 1.0) > 1e-6 for t in c.onsets]))
        return (len(c.steps) / span, float(leaps.mean()), float(np.mean(c.steps)) / max(len(self.available) - 1, 1), slope, synco)

    def s_sem(self, c: Candidate) -> float:
        """S_sem in [0, 1]: closeness of the candidate's features to its style's targets."""
        target = STYLE_TARGETS.get(self.plan.style, STYLE_TARGETS["joyful"])
        distance = np.mean([min(1.0, abs(a - b) / s) for a, b, s in zip(self._features(c), target, FEATURE_SCALES)])
        return float(1.0 - distance)

    def s_mus(self, c: Candidate) -> float:
        """S_mus in [0, 1]: scale membership, chord tones on strong beats, smoothness and cadence."""
        pcs = [int(self.midi[s]) % 12 for s in c.steps]
        in_scale = np.mean([p in self.scale for p in pcs])
        strong = [p for p, t in zip(pcs, c.onsets) if abs(t % self.bar) < 1e-6 or abs(t % 2.0) < 1e-6]
        chord_tones = np.mean([any(p in ch for ch in self.chords) for p in strong]) if strong else 0.5
        smooth = np.mean([MELODIC_WEIGHT.get(min(abs(b - a), 6), 0.2) for a, b in zip(c.steps, c.steps[1:])]) if len(c.steps) > 1 else 1.0
        cadence = 1.0 if pcs[-1] == self.tonic_pc else 0.7 if pcs[-1] in self.chords[0] | self.chords[2] else 0.3
        return float(0.3 * in_scale + 0.25 * chord_tones + 0.25 * smooth + 0.2 * cadence)

    def s_nov(self, c: Candidate, seed_steps: tuple[int, ...]) -> float:
        """S_nov in [0, 1]: highest at a normalised edit distance of 0.5 from the seed's steps."""
        d = _edit_distance(seed_steps, c.steps[: len(seed_steps)])
        return float(max(0.0, 1.0 - abs(d - 0.5) / 0.5))

    def c_phy(self, c: Candidate, hands: tuple[str, ...]) -> float:
        """C_phy in [0, 1]: mean tube travel per second between one arm's consecutive notes, saturating at 12
        tubes/s."""
        beat_s = 60.0 / self.plan.tempo_bpm
        last: dict[str, tuple[int, float]] = {}
        costs = []
        for step, t, hand in zip(c.steps, c.onsets, hands):
            if hand in last:
                prev_step, prev_t = last[hand]
                dt = max((t - prev_t) * beat_s, 1e-3)
                costs.append(min(1.0, abs(step - prev_step) / dt / 12.0))  # 12 tubes/s saturates the cost
            last[hand] = (step, t)
        return float(np.mean(costs)) if costs else 0.0

    def hands(self, c: Candidate) -> tuple[str, ...] | None:
        """Arm per note: the side of the rack the tube is on (low notes hang on the left), the
        other arm when that one struck less than `min_arm_interval_s` ago; None if neither can."""
        beat_s = 60.0 / self.plan.tempo_bpm
        middle = (len(self.available) - 1) / 2.0
        free_at = {"left": -np.inf, "right": -np.inf}
        out = []
        for step, t in zip(c.steps, c.onsets):
            now = t * beat_s
            preferred = "left" if step < middle or (step == middle and len(out) % 2 == 0) else "right"
            for hand in (preferred, "right" if preferred == "left" else "left"):
                if now - free_at[hand] >= self.config.min_arm_interval_s - 1e-9:
                    out.append(hand)
                    free_at[hand] = now
                    break
            else:
                return None
        return tuple(out)

    def timing_ok(self, c: Candidate) -> bool:
        """Onsets far enough apart for two alternating arms, and an arm free for every note."""
        beat_s = 60.0 / self.plan.tempo_bpm
        spaced = all((b - a) * beat_s >= self.config.min_ioi_s - 1e-9 for a, b in zip(c.onsets, c.onsets[1:]))
        return spaced and self.hands(c) is not None

    # ---------------------------------------------------------------- selection
    def respond(self, seed: tuple[str, ...], seed_durations: tuple[float, ...]) -> Response:
        """N^r: the playable candidate (hands assignable, similar enough to the seed unless an echo) with the
        highest weighted score."""
        seed_steps = tuple(self.snap(note_to_midi(n)) for n in seed)
        cfg = self.config
        if self.plan.intent == "echo" or self.plan.robot_role == "echo":
            pool = [
                Candidate(
                    "echo",
                    seed_steps,
                    *(tuple(float(x) for x in np.concatenate([[0.0], np.cumsum(seed_durations)[:-1]])), tuple(seed_durations)),
                )
            ]
        else:
            pool = self.candidates(seed, seed_durations)
        considered = len(pool)
        echo = pool[0].operation == "echo"
        playable = [
            c
            for c in pool
            if self.timing_ok(c) and (echo or (c.steps != seed_steps and motif_similarity(seed_steps, c.steps) >= cfg.min_similarity))
        ]
        if not playable:
            raise ValueError(f"no candidate response is playable at {self.plan.tempo_bpm:.0f} BPM with tubes {list(self.available)}")
        best, best_value, best_scores = None, -np.inf, {}
        for c in playable:  # stable: the first of equal-valued candidates wins
            hands = self.hands(c)
            scores = {
                "S_sem": self.s_sem(c),
                "S_mus": self.s_mus(c),
                "S_nov": 0.0 if echo else self.s_nov(c, seed_steps),
                "C_phy": self.c_phy(c, hands),
            }
            value = cfg.alpha * scores["S_sem"] + cfg.beta * scores["S_mus"] + cfg.gamma * scores["S_nov"] - cfg.eta * scores["C_phy"]
            if value > best_value + 1e-12:
                best, best_value, best_scores = (
                    c,
                    value,
                    {**scores, "objective": value, "motif_similarity": motif_similarity(seed_steps, c.steps)},
                )
        offset = float(np.ceil(sum(seed_durations) / self.bar) * self.bar)  # the response starts on the next bar
        base_velocity = DYNAMIC_VELOCITY[self.plan.dynamics]
        notes = tuple(
            Note(self.available[s], offset + t, d, float(min(1.0, base_velocity + (0.15 if abs(t % self.bar) < 1e-6 else 0.0))), h)
            for s, t, d, h in zip(best.steps, best.onsets, best.durations, self.hands(best))
        )
        return Response(
            NotePlan(notes, self.plan.tempo_bpm, self.plan.meter),
            best.operation,
            {k: round(float(v), 4) for k, v in best_scores.items()},
            considered,
            len(playable),
        )


def respond(
    plan: StructuredPlan, seed: tuple[str, ...], seed_durations: tuple[float, ...], config: VariationConfig = VariationConfig()
) -> Response:
    """f_plan(N^u, Z_t, c): the response on `plan.available_notes`."""
    return Variator(plan, plan.available_notes, config).respond(seed, seed_durations)
