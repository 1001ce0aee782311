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
        description="Hear every strike on a known instrument as the listeners and Acc_t do (ringing subtraction: "
        "what each onset newly sounds, up to two notes an onset; E-053, E-061) (--instrument JSON: notes, "
        "fundamentals_hz, partial_ratios; default: the params rack at equal temperament; --energy-gain: the "
        "energy-gain transcriber of E-049; --unknown-instrument: onsets and yin pitch), and quantise to the beat "
        "grid at --tempo (quarter-note BPM).",
    )
    t.add_argument("audio", type=Path, help="WAV/FLAC/OGG file (mono or mixed down)")
    t.add_argument("--tempo", type=tempo_bpm, required=True, help="session tempo, quarter-note BPM")
    t.add_argument("--instrument", type=Path, help="instrument JSON")
    t.add_argument("--unknown-instrument", action="store_true", help="no instrument model: pitch by yin")
    t.add_argument("--energy-gain", action="store_true", help="the energy-gain transcriber (misses about a third of re-strikes)")
    add_params_options(t)
    t.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """`copolicy transcribe`: the notes heard in an audio file (onsets in s and beats, durations in beats, F_s in
    Hz)."""
    from cocreation.listeners import STRIKE_HEARING_CONFIG
    from copolicy.params import params_from_args
    from pipeline.music.instrument import Instrument
    from pipeline.music.strike_hearing import hear_strikes
    from pipeline.music.transcribe import load_audio, transcribe

    if args.unknown_instrument:
        instrument = None
    elif args.instrument is not None:
        instrument = Instrument.from_json(args.instrument)
    else:
        instrument = Instrument.nominal(params_from_args(args).world.rack.notes)
    audio, sr = load_audio(args.audio)
    if instrument is None or args.energy_gain:
        notes = transcribe(audio, sr, args.tempo, instrument)
    else:
        notes = hear_strikes(audio, sr, args.tempo, instrument, STRIKE_HEARING_CONFIG)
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
