"""What a computational listener measures in the robot's part of a clip, each feature in [0, 1].

The robot part is the list of (onset s, note) the listener heard after the response start, the
briefed human notes removed (`cocreation.listeners.robot_part`). Steps are tube indices
on the rack (scale steps on the diatonic rack). Features ask whether the part is an *answer* to
this seed under this brief, not only whether its notes are pleasant:

  style_match  closeness of (note density, mean leap, register, contour slope, syncopation) to the
               intended style's targets (`cocreation.planner.variation.STYLE_TARGETS`, which the planner
               also optimises: a known bias of this proxy)
  novelty      related to the seed but not a replay of it: r = d / d_chance, d the normalised edit
               distance between the seed's steps and the response's first len(seed) steps, d_chance
               its mean for random lines of as many tubes of the rack (`chance_distance`), so r = 0
               is a copy and r = 1 no more related than chance; a tent peaked at r = NOVELTY_PEAK,
               zero at NOVELTY_PEAK +- NOVELTY_HALF_WIDTH (E-060: a raw-d tent peaked at 0.5 gave a
               random scatter over a 7-tube rack ~0.4, since chance alone keeps d near 0.8), times
               min(1, (1 - copy) / COPY_MARGIN): a part whose heard notes are all the seed's notes in
               the seed's order (a playback, even one the listener half missed) is no new material
  copy         share of the heard notes that replay the seed in order: LCS(seed, part) / len(part)
  overlap      the part's pitch material shared with the seed's: histogram intersection of the
               two pitch-class distributions
  motif        the seed's interval pattern heard in the response: the best share of the seed's step
               intervals found exactly, in one contiguous window, under identity / inversion /
               retrograde / retrograde inversion, at any transposition
  rhythm       share of the response's inter-onset intervals that are a duration of the seed's
               rhythm, augmented or diminished (x 0.5, 1, 2), within `RHYTHM_TOLERANCE_S`
  timing       mean over notes of exp(-(d / TIMING_SCALE_S)^2), d the distance to the nearest line of
               the seed's metrical grid (half its shortest duration, at most an 8th note)
  variety      normalised entropy of the heard pitches (a drone scores 0)
  cadence      the last note's stability in the seed's key (tonic 1, fifth 0.8, third 0.6, else 0),
               times its timing
  tonal        share of on-beat notes that belong to the tonic triad
  key_fit      share of heard pitches in the seed's key
  smoothness   melodic interval weights (scale steps; `MELODIC_WEIGHT`)
  fullness     min(1, heard notes per bar / 2)
  interleave   share of robot onsets not within 80 ms of a human onset (concerto)
  consonance   share of robot notes consonant (unison, 3rd, 5th, 6th, octave) with the sounding human note (concerto)

A missing note leaves a hole that `rhythm`, `fullness` and `motif` hear; a wrong tube breaks
`motif`, `tonal` and `cadence`; a late or early strike lowers `timing` and `rhythm`.
"""

from __future__ import annotations

import functools

import numpy as np

from cocreation.planner.parsers import estimate_key
from cocreation.planner.variation import FEATURE_SCALES, MELODIC_WEIGHT, STYLE_TARGETS, _edit_distance, _lcs
from pipeline.music.pitch import note_to_midi

FEATURES = (
    "style_match",
    "novelty",
    "copy",
    "overlap",
    "motif",
    "rhythm",
    "timing",
    "variety",
    "cadence",
    "tonal",
    "key_fit",
    "smoothness",
    "fullness",
    "interleave",
    "consonance",
)
HUMAN_MATCH_S = 0.08
CONSONANT = {0, 3, 4, 7, 8, 9}  # semitones mod 12
RHYTHM_TOLERANCE_S = 0.06
TIMING_SCALE_S = 0.05
ON_BEAT = 0.1  # beats: a note this close to a beat line is on the beat
COPY_MARGIN = 0.3  # novelty is full once this share of the heard notes is not a replay of the seed
NOVELTY_PEAK, NOVELTY_HALF_WIDTH = 0.6, 0.4  # of r = d / d_chance (E-060, chosen on the default + heldout controls)
CHANCE_DRAWS = 200  # random lines per d_chance


def seed_key(seed_notes: tuple[str, ...]) -> tuple[int, bool, set[int]]:
    """(tonic pitch class, major, scale pitch classes) of the seed's estimated key (`estimate_key`)."""
    key = estimate_key(seed_notes)
    tonic, major = note_to_midi(key.split()[0] + "4") % 12, key.endswith("major")
    return tonic, major, {(tonic + s) % 12 for s in ((0, 2, 4, 5, 7, 9, 11) if major else (0, 2, 3, 5, 7, 8, 10))}


def motif_relation(seed_steps: list[int], steps: list[int]) -> float:
    """Best contiguous-window match of the seed's intervals in the response's (see module doc)."""
    seed = np.diff(seed_steps).astype(int)
    resp = np.diff(steps).astype(int)
    if len(seed) == 0:
        return 1.0 if len(steps) else 0.0
    if len(resp) == 0:
        return 0.0
    best = 0.0
    for v in (seed, -seed, -seed[::-1], seed[::-1]):
        for o in range(max(1, len(resp) - len(v) + 1)):
            window = resp[o : o + len(v)]
            best = max(best, float(np.sum(window == v[: len(window)])) / len(v))
    return best


def _pitch_class_overlap(names: list[str], seed_notes: tuple[str, ...]) -> float:
    def hist(ns):
        pcs = [note_to_midi(n) % 12 for n in ns]
        return {pc: pcs.count(pc) / len(pcs) for pc in set(pcs)}

    part, seed = hist(names), hist(list(seed_notes))
    return float(sum(min(p, seed.get(pc, 0.0)) for pc, p in part.items()))


def _entropy(names: list[str]) -> float:
    if len(names) < 2:
        return 0.0
    _, counts = np.unique(names, return_counts=True)
    p = counts / counts.sum()
    return float(-(p * np.log(p)).sum() / np.log(min(len(names), 7)))


def _stability(pc: int, tonic: int, major: bool) -> float:
    return {0: 1.0, 7: 0.8, (4 if major else 3): 0.6}.get((pc - tonic) % 12, 0.0)


@functools.cache
def chance_distance(seed_steps: tuple[int, ...], n: int, n_tubes: int) -> float:
    """Mean normalised edit distance between the seed's steps and `CHANCE_DRAWS` random lines of
    min(n, len(seed)) tubes drawn uniformly from a rack of `n_tubes` (seeded by the arguments: the
    same value for the same seed, part length and rack)."""
    rng = np.random.default_rng([n, n_tubes, *seed_steps])
    k = min(n, len(seed_steps))
    return float(np.mean([_edit_distance(seed_steps, tuple(rng.integers(0, n_tubes, k).tolist())) for _ in range(CHANCE_DRAWS)]))


def features(robot: list[tuple[float, str]], brief) -> dict[str, float]:
    """Feature name -> value in [0, 1] for the heard robot part under `brief` (a `Brief`)."""
    if not robot:
        return dict.fromkeys(FEATURES, 0.0)
    robot = sorted(robot)
    beat_s = 60.0 / brief.tempo_bpm
    onsets = np.array([t for t, _ in robot])
    names = [n for _, n in robot]
    steps = [brief.instrument.index(n) for n in names]
    seed_steps = [brief.instrument.index(n) for n in brief.seed_notes if n in brief.instrument]
    span_beats = 2 * brief.meter_beats
    beats = (onsets - brief.response_start_s) / beat_s
    tonic, major, scale = seed_key(brief.seed_notes)
    triad = {tonic, (tonic + (4 if major else 3)) % 12, (tonic + 7) % 12}

    leaps = np.abs(np.diff(steps)) if len(steps) > 1 else np.zeros(1)
    slope = float(np.polyfit(np.arange(len(steps)), steps, 1)[0]) if len(steps) > 1 else 0.0
    synco = float(np.mean([abs(b - round(b)) > 0.15 for b in beats]))
    observed = (len(steps) / span_beats, float(leaps.mean()), float(np.mean(steps)) / max(len(brief.instrument) - 1, 1), slope, synco)
    style_match = 1.0 - float(
        np.mean([min(1.0, abs(a - b) / s) for a, b, s in zip(observed, STYLE_TARGETS[brief.intended_style], FEATURE_SCALES)])
    )

    grid = min(min(brief.seed_beats) / 2.0, 0.5)
    deviation_s = np.abs(beats / grid - np.round(beats / grid)) * grid * beat_s
    timing_each = np.exp(-((deviation_s / TIMING_SCALE_S) ** 2))
    iois = np.diff(onsets)
    durations = {d * f * beat_s for d in brief.seed_beats for f in (0.5, 1.0, 2.0)}
    rhythm = float(np.mean([min(abs(i - d) for d in durations) <= RHYTHM_TOLERANCE_S for i in iois])) if len(iois) else 0.0
    on_beat = [n for n, b in zip(names, beats) if abs(b - round(b)) <= ON_BEAT] or names
    last_pc = note_to_midi(names[-1]) % 12

    human = sorted(zip(brief.human_onsets_s, brief.human_notes))
    interleave = float(np.mean([all(abs(t - h) > HUMAN_MATCH_S for h, _ in human) for t in onsets])) if human else 1.0

    def sounding(t: float) -> str | None:
        before = [n for h, n in human if h <= t + HUMAN_MATCH_S]
        return before[-1] if before else None

    pairs = [(n, sounding(t)) for t, n in robot]
    pairs = [(a, b) for a, b in pairs if b is not None]
    consonance = float(np.mean([abs(note_to_midi(a) - note_to_midi(b)) % 12 in CONSONANT for a, b in pairs])) if pairs else 0.5
    d = _edit_distance(tuple(seed_steps), tuple(steps[: len(seed_steps)]))
    r = d / max(chance_distance(tuple(seed_steps), len(steps), len(brief.instrument)), 1e-9) if seed_steps else 1.0
    copy = _lcs(seed_steps, steps) / len(steps)
    return {
        "style_match": style_match,
        "novelty": float(max(0.0, 1.0 - abs(r - NOVELTY_PEAK) / NOVELTY_HALF_WIDTH)) * min(1.0, (1.0 - copy) / COPY_MARGIN),
        "copy": float(copy),
        "overlap": _pitch_class_overlap(names, brief.seed_notes) if brief.seed_notes else 0.0,
        "motif": motif_relation(seed_steps, steps),
        "rhythm": rhythm,
        "timing": float(timing_each.mean()),
        "variety": _entropy(names),
        "cadence": _stability(last_pc, tonic, major) * float(timing_each[-1]),
        "tonal": float(np.mean([note_to_midi(n) % 12 in triad for n in on_beat])),
        "key_fit": float(np.mean([note_to_midi(n) % 12 in scale for n in names])),
        "smoothness": float(np.mean([MELODIC_WEIGHT.get(min(abs(b - a), 6), 0.2) for a, b in zip(steps, steps[1:])]))
        if len(steps) > 1
        else 0.5,
        "fullness": float(min(1.0, len(steps) / 2.0 / (span_beats / brief.meter_beats))),
        "interleave": interleave,
        "consonance": consonance,
    }
