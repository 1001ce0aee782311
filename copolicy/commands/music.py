"""`copolicy transcribe`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from copolicy.options import add_params_options, tempo_bpm


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy transcribe`."""
    t = sub.add_parser(
        "transcribe",
        help="audio -> notes (onsets in s and beats, durations in beats, detected frequency F_s in Hz)",
        description="Detect onsets, identify each struck note by template matching against the instrument's partials "
        "(--instrument JSON: notes, fundamentals_hz, partial_ratios; default: the params rack at equal temperament; "
        "--unknown-instrument uses yin instead), and quantise to the beat grid at --tempo (quarter-note BPM).",
    )
    t.add_argument("audio", type=Path, help="WAV/FLAC/OGG file (mono or mixed down)")
    t.add_argument("--tempo", type=tempo_bpm, required=True, help="session tempo, quarter-note BPM")
    t.add_argument("--instrument", type=Path, help="instrument JSON")
    t.add_argument("--unknown-instrument", action="store_true", help="no instrument model: pitch by yin")
    add_params_options(t)
    t.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """`copolicy transcribe`: the notes heard in an audio file (onsets in s and beats, durations in beats, F_s in
    Hz)."""
    from copolicy.params import params_from_args
    from pipeline.music.instrument import Instrument
    from pipeline.music.transcribe import load_audio, transcribe

    if args.unknown_instrument:
        instrument = None
    elif args.instrument is not None:
        instrument = Instrument.from_json(args.instrument)
    else:
        instrument = Instrument.nominal(params_from_args(args).world.rack.notes)
    audio, sr = load_audio(args.audio)
    notes = transcribe(audio, sr, args.tempo, instrument)
    print(
        json.dumps(
            {
                "audio": str(args.audio),
                "tempo_bpm": args.tempo,
                "instrument": instrument.to_dict() if instrument else None,
                "notes": [n.to_dict() for n in notes],
            },
            indent=2,
        )
    )
    return 0
