"""`copolicy plan`: instruction + seed + constraints -> structured plan Z_t and response N^r (JSON)."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from copolicy.commands.anchors import DEFAULT_BANK
from copolicy.options import add_params_options, port_number, tempo_bpm


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy plan` and `copolicy serve`."""
    p = sub.add_parser(
        "plan",
        help="plan a complementary response to a human seed under the rack's constraints",
        description="Parse the instruction into a structured plan (backends: anchored, unanchored, transformers, openai), "
        "then choose the response N^r = argmax alpha*S_sem + beta*S_mus + gamma*S_nov - eta*C_phy over playable "
        "variations of the seed. Onsets/durations in beats, tempo in quarter-note BPM. Prints JSON.",
    )
    said = p.add_mutually_exclusive_group(required=True)
    said.add_argument("--instruction", help="the instruction as text")
    said.add_argument(
        "--instruction-audio",
        type=Path,
        help="the instruction as speech (WAV/FLAC), transcribed offline "
        "(pocketsphinx, constrained to the project's vocabulary with an open-vocabulary fallback)",
    )
    seed = p.add_mutually_exclusive_group(required=True)
    seed.add_argument("--seed-notes", help="comma-separated, optional :beats, e.g. C4,E4,G4:2")
    seed.add_argument("--seed-audio", type=Path, help="transcribe the seed from this audio file")
    p.add_argument("--occluded", default="", help="comma-separated tubes hidden by occluders")
    p.add_argument("--vibrating", default="", help="comma-separated tubes still swinging")
    p.add_argument("--unreachable", default="", help="comma-separated tubes no arm can reach")
    p.add_argument("--tempo", type=tempo_bpm, help="tempo in BPM (default: the planner's choice)")
    p.add_argument("--frame", type=Path, help="the egocentric frame (PNG) for the vision-language backends (transformers, openai)")
    p.add_argument("--planner", default="anchored", choices=sorted(PLANNERS))
    p.add_argument("--bank", type=Path, default=DEFAULT_BANK)
    p.add_argument("--model-path", type=Path, help="transformers: local Qwen2-VL-family checkpoint")
    p.add_argument("--endpoint", help="openai: base URL, e.g. http://127.0.0.1:8000/v1")
    p.add_argument("--model", default="Qwen/Qwen2.5-VL-7B-Instruct", help="openai: served model name")
    p.add_argument("--midi", type=Path, help="also write seed + response as MIDI")
    p.add_argument("--force", action="store_true", help="replace an existing --midi file that `copolicy plan` did not write")
    add_params_options(p)
    p.set_defaults(handler=run)

    v = sub.add_parser(
        "serve",
        help="serve the planner over local HTTP (POST /plan, GET /health); the bank is loaded once",
        description="A long-lived planner for interactive use: POST /plan with a JSON object {instruction, seed_notes, "
        "[seed_durations_beats], [occluded], [vibrating], [unreachable], [tempo_bpm]} answers with the record "
        "`copolicy plan` prints plus service_ms. Binds 127.0.0.1 by default.",
    )
    v.add_argument("--planner", default="anchored", choices=["anchored", "unanchored"])
    v.add_argument("--bank", type=Path, default=DEFAULT_BANK)
    v.add_argument("--host", default="127.0.0.1")
    v.add_argument("--port", type=port_number, default=8765)
    add_params_options(v)
    v.set_defaults(handler=run_serve)


def _anchored(args, bank):
    from cocreation.planner.parsers import AnchoredParser

    return AnchoredParser(bank())


def _unanchored(args, bank):
    from cocreation.planner.parsers import UnanchoredParser

    return UnanchoredParser()


def _transformers(args, bank):
    from cocreation.planner.parsers import AnchoredParser, TransformersParser

    if args.model_path is None:
        raise ValueError("--planner transformers needs --model-path (a local checkpoint; nothing is downloaded)")
    return TransformersParser(args.model_path, AnchoredParser(bank()), bank())


def _openai(args, bank):
    from cocreation.planner.parsers import AnchoredParser, OpenAIParser

    if args.endpoint is None:
        raise ValueError("--planner openai needs --endpoint (an OpenAI-compatible base URL)")
    return OpenAIParser(args.endpoint, args.model, AnchoredParser(bank()), bank())


PLANNERS = {"anchored": _anchored, "unanchored": _unanchored, "transformers": _transformers, "openai": _openai}


def _notes(text: str) -> tuple[str, ...]:
    return tuple(n.strip() for n in text.split(",") if n.strip())


def _frame_png(path: Path) -> bytes:
    """The file's bytes, checked to be a PNG image."""
    data = path.read_bytes()
    if not data.startswith(b"\x89PNG\r\n\x1a\n"):
        raise ValueError(f"--frame {path}: not a PNG file (expected the 8-byte PNG signature)")
    return data


def run(args: argparse.Namespace) -> int:
    """`copolicy plan`: one instruction and seed planned, the plan and response printed as JSON."""
    from functools import lru_cache

    from cocreation.anchors.bank import AnchorBank
    from cocreation.planner.midi import check_midi_target, write_midi
    from cocreation.planner.request import PlanRequest
    from cocreation.planner.service import plan_record
    from cocreation.planner.variation import respond
    from copolicy.params import params_from_args
    from pipeline.music.instrument import Instrument
    from pipeline.music.transcribe import load_audio, transcribe

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    params = params_from_args(args)
    if args.midi:
        check_midi_target(args.midi, args.force)  # before any planning: nothing is written on a bad path
    instrument = params.world.rack.notes
    if args.seed_notes:
        items = [s.split(":") for s in _notes(args.seed_notes)]
        seed = tuple(i[0] for i in items)
        durations = tuple(float(i[1]) if len(i) > 1 else 1.0 for i in items)
    else:
        audio, sr = load_audio(args.seed_audio)
        heard = transcribe(audio, sr, args.tempo or 100.0, Instrument.nominal(instrument))
        if not heard:
            raise ValueError(f"{args.seed_audio}: no notes heard")
        seed, durations = tuple(n.note for n in heard), tuple(n.duration_beats for n in heard)
    instruction, speech = args.instruction, None
    if args.instruction_audio is not None:
        from cocreation.speech.recognize import transcribe_file

        speech = transcribe_file(args.instruction_audio)
        instruction = speech.text
    request = PlanRequest(
        instruction,
        seed,
        durations,
        instrument,
        _notes(args.occluded),
        _notes(args.vibrating),
        _notes(args.unreachable),
        args.tempo,
        frame_png=_frame_png(args.frame) if args.frame else None,
    )
    bank = lru_cache(maxsize=1)(lambda: AnchorBank.load(args.bank, params.anchors))
    parsed = PLANNERS[args.planner](args, bank).parse(request)
    response = respond(parsed.plan, seed, durations)
    if args.midi:
        write_midi(args.midi, seed, durations, response.plan)
    record = plan_record(parsed, response)
    if speech is not None:
        record["instruction_speech"] = speech.to_dict()
    print(json.dumps(record, indent=2, allow_nan=False))
    return 0


def run_serve(args: argparse.Namespace) -> int:
    """`copolicy serve`: the planner over local HTTP (POST /plan, GET /health) until interrupted."""
    from cocreation.anchors.bank import AnchorBank
    from cocreation.planner.service import PlanService, make_server
    from copolicy.params import params_from_args
    from infra.serving import listening, serve_until_interrupted

    params = params_from_args(args)
    parser = PLANNERS[args.planner](args, lambda: AnchorBank.load(args.bank, params.anchors))
    service = PlanService(parser, params.world.rack.notes)
    server = listening(lambda: make_server(service, args.host, args.port), args.host, args.port)
    return serve_until_interrupted(server, f"serve: {args.planner} planner (POST /plan, GET /health)")
