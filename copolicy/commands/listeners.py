"""`copolicy listeners score`: the computational panel (a PROXY) rates one clip of any origin.

The brief comes from the sessions file: the session's kind, intended style and seed; the human is
assumed to play the seed from `--seed-start` (default: the set's lead-in) at `--tempo`, and in
concerto sessions to keep playing it under the response. The instrument is the params' rack,
in tune. Prints JSON {"axes": {axis: panel mean}, "raters": [...], "features": {...}, "heard": [...]}.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from copolicy.options import add_params_options, beats_per_bar, non_negative_number, tempo_bpm


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy listeners score`."""
    p = sub.add_parser(
        "listeners",
        help="computational listeners (proxy raters): score any clip",
        description="Audit the computational panel on your own recordings.",
    )
    inner = p.add_subparsers(dest="listeners_command", required=True, metavar="ACTION")
    s = inner.add_parser(
        "score",
        help="rate one WAV/FLAC clip with the panel, as a session's brief",
        description="Transcribes the clip, removes the briefed human part and rates the robot's part with every computational "
        "listener (a PROXY for human experts). Prints JSON to stdout.",
    )
    s.add_argument("--session", required=True, help="session id in the sessions file")
    s.add_argument("--clip", type=Path, required=True, help="audio file (WAV, FLAC, ...; mono or mixed down)")
    s.add_argument("--tempo", type=tempo_bpm, required=True, help="BPM of the clip")
    s.add_argument("--response-start", type=non_negative_number, required=True, help="seconds: where the robot's part starts")
    s.add_argument("--sessions", help="built-in session set or a YAML/JSON file (default: params cocreate.sessions)")
    s.add_argument(
        "--seed-start", type=non_negative_number, help="seconds: where the human's seed starts (default: the session set's lead_in_s)"
    )
    s.add_argument("--meter-beats", type=beats_per_bar, default=4.0, help="beats per bar (default 4)")
    add_params_options(s)
    s.set_defaults(handler=run)


def score_clip(audio, sample_rate: int, brief, raters: int, panel_seed: int) -> dict:
    """{"axes", "raters", "features", "heard"} of one clip; rater i draws its noise from [panel_seed, i]."""
    import numpy as np

    from cocreation.features import features
    from cocreation.listeners import make_panel, robot_part

    heard = robot_part(audio, sample_rate, brief)
    feats = features(heard, brief)
    rows = []
    for i, listener in enumerate(make_panel(raters, panel_seed)):
        rows.append({"rater_id": listener.rater_id, **listener.rate(feats, brief.kind, np.random.default_rng([panel_seed, i]))})
    axes = {axis: round(float(np.mean([r[axis] for r in rows])), 2) for axis in rows[0] if axis != "rater_id"}
    return {
        "axes": axes,
        "raters": rows,
        "features": {k: round(v, 4) for k, v in feats.items()},
        "heard": [{"onset_s": round(t, 3), "note": n} for t, n in heard],
    }


def run(args: argparse.Namespace) -> int:
    """`copolicy listeners score`: one clip rated by the proxy panel against a session's brief."""
    from cocreation.listeners import Brief
    from cocreation.sessions import load_sessions
    from cocreation.study import human_part
    from copolicy.params import params_from_args
    from pipeline.music.transcribe import load_audio
    from pipeline.sim.scene import Scene, tube_frequencies_hz

    params = params_from_args(args)
    sessions = load_sessions(args.sessions or params.cocreate.sessions)
    by_id = {s.id: s for s in sessions.sessions}
    if args.session not in by_id:
        raise ValueError(f"session {args.session!r} is not in session set {sessions.name!r} (sessions: {sorted(by_id)})")
    if not 20.0 <= args.tempo <= 300.0:
        raise ValueError(f"--tempo must be in [20, 300] BPM, got {args.tempo}")
    session = by_id[args.session]
    audio, sr = load_audio(args.clip)
    if len(audio) == 0:
        raise ValueError(f"{args.clip}: the clip has no samples")
    duration_s = len(audio) / sr
    if not 0.0 <= args.response_start < duration_s:
        raise ValueError(f"--response-start {args.response_start} s is outside the clip (0 to {duration_s:.2f} s)")
    seed_start = sessions.lead_in_s if args.seed_start is None else args.seed_start
    beat_s = 60.0 / args.tempo
    human = human_part(session, args.meter_beats, (args.response_start - seed_start) / beat_s, (duration_s - seed_start) / beat_s)
    rack = params.world.rack
    brief = Brief(
        session.kind,
        session.intended_style,
        session.seed_notes,
        session.seed_beats,
        args.tempo,
        args.meter_beats,
        args.response_start,
        tuple(n for n, _ in human),
        tuple(seed_start + b * beat_s for _, b in human),
        rack.notes,
        tuple(float(f) for f in tube_frequencies_hz(rack, Scene.nominal(len(rack.notes)))),
    )
    result = score_clip(audio, sr, brief, params.cocreate.raters, params.cocreate.panel_seed)
    print(json.dumps({"session": session.id, "clip": str(args.clip), "proxy": True, **result}, indent=2))
    return 0
