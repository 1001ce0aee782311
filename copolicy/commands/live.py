"""`copolicy live`: one human-robot interaction end to end in the simulator, in simulated real time."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from copolicy.commands.anchors import DEFAULT_BANK
from copolicy.options import add_force_option, add_params_options, non_negative_int, non_negative_number, positive_number


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy live`."""
    p = sub.add_parser(
        "live",
        help="one live interaction: hear the seed, plan, strike the response in time (simulated real time)",
        description="The seed arrives as audio in chunks; the robot commits (anticipate: in time for the first beat after the seed; "
        "end: after the whole seed), transcribes, plans and strikes each response note with the policy on the current frame. "
        "Writes OUT/heard.wav (human + robot), OUT/interaction.mid and OUT/timeline.json (per note: planned, command and "
        "contact time, call latency, timing error) and prints the latency from the end of the seed to the first robot onset.",
    )
    seed = p.add_mutually_exclusive_group(required=True)
    seed.add_argument(
        "--seed-notes", help="the human's seed, synthesised on the beat grid: comma-separated, optional :beats, e.g. C4,E4,G4:2"
    )
    seed.add_argument("--seed-audio", type=Path, help="the human's seed as audio (beat 0 at --lead-in-s)")
    p.add_argument("--seed-beats", type=positive_number, help="--seed-audio: the seed's length in beats (default: it ends with the file)")
    said = p.add_mutually_exclusive_group(required=True)
    said.add_argument("--instruction", help="the instruction as text")
    said.add_argument(
        "--speech", "--instruction-audio", dest="speech", type=Path, help="the instruction as speech (WAV/FLAC), transcribed offline"
    )
    p.add_argument("--policy", default="expert", help="'expert' or a registry name (with --checkpoint)")
    p.add_argument("--checkpoint", type=Path, help="a trained run, e.g. runs/train/gmp/0")
    p.add_argument("--planner", default="anchored", choices=["anchored", "unanchored"])
    p.add_argument("--bank", type=Path, default=DEFAULT_BANK)
    p.add_argument("--tempo", type=positive_number, default=120.0, help="BPM of the seed's beat grid and the response")
    p.add_argument("--commit", default="anticipate", choices=["anticipate", "end"])
    p.add_argument("--chunk-s", type=positive_number, default=0.05, help="the seed audio arrives in chunks of this length (s)")
    p.add_argument("--lead-in-s", type=non_negative_number, default=0.5, help="beat 0 of the grid (s into the seed audio)")
    p.add_argument("--scene-seed", type=non_negative_int, default=0, help="the simulated scene (rack pose, lighting, detuning)")
    p.add_argument("--out", type=Path, required=True)
    add_params_options(p)
    add_force_option(p)
    p.set_defaults(handler=run)


def _seed_notes(text: str) -> tuple[tuple[str, ...], tuple[float, ...]]:
    items = [s.strip().split(":") for s in text.split(",") if s.strip()]
    if not items:
        raise ValueError("--seed-notes: expected at least one note, e.g. C4,E4,G4:2")
    try:
        return tuple(i[0] for i in items), tuple(float(i[1]) if len(i) > 1 else 1.0 for i in items)
    except ValueError:
        raise ValueError(f"--seed-notes {text!r}: a duration after ':' must be a number of beats") from None


def run(args: argparse.Namespace) -> int:
    """`copolicy live`: a human seed answered by the planner and a policy in one loop, the clip and timeline
    written."""
    import numpy as np
    import torch

    from cocreation.anchors.bank import AnchorBank
    from cocreation.live import LiveConfig, run_live
    from cocreation.perform import reachability
    from cocreation.planner.parsers import AnchoredParser, UnanchoredParser
    from copolicy.params import params_from_args
    from infra.outputs import own_output
    from pipeline.sim.scene import sample_scene

    own_output(args.out, "live", inputs=[args.checkpoint, args.bank, args.seed_audio, args.speech], force=args.force)

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    torch.set_num_threads(1)
    params = params_from_args(args)
    world, teleop = params.world, params.teleop
    config = LiveConfig(args.tempo, args.lead_in_s, args.chunk_s, args.commit)
    scene = sample_scene(
        world.rack, world.randomization, world.sound.detune_cents_max, np.random.default_rng(np.random.SeedSequence([args.scene_seed, 7]))
    )
    instruction, speech = _instruction(args)
    audio, rate, seed_end_s = _seed_audio(args, world, scene, config)
    controller = _controller(args, teleop)
    parser = AnchoredParser(AnchorBank.load(args.bank, params.anchors)) if args.planner == "anchored" else UnanchoredParser()
    result = run_live(
        controller,
        parser,
        instruction,
        audio,
        rate,
        seed_end_s,
        world,
        teleop,
        scene,
        reachability(world, scene, teleop),
        config,
        args.scene_seed,
    )
    timeline = {
        **result.timeline,
        "policy": args.policy,
        "checkpoint": None if args.checkpoint is None else str(args.checkpoint),
        "instruction": instruction,
        **({"instruction_speech": speech.to_dict()} if speech else {}),
    }
    _write_outputs(args.out, result, timeline, config)
    _print_timeline(timeline)
    latency = "no onset" if timeline["latency_s"] is None else f"{timeline['latency_s']:.3f} s"
    print(
        f"live: {args.policy}, {config.tempo_bpm:g} BPM, commit {config.commit} at {timeline['commit_s']:.2f} s (seed ends {seed_end_s:.2f} s); "
        f"transcribe {timeline['transcribe_ms']:.0f} ms, plan {timeline['plan_ms']:.0f} ms; seed end -> first robot onset {latency} "
        f"({'on' if timeline['on_next_beat'] else 'not on'} the next beat, {timeline['beats_after_target']} beat(s) after it); "
        f"{timeline['notes_struck']}/{len(timeline['notes'])} notes struck; wrote {args.out}"
    )
    return 0


def _instruction(args: argparse.Namespace):
    """(the instruction text, the speech transcription it came from or None)."""
    if args.speech is None:
        return args.instruction, None
    from cocreation.speech.recognize import transcribe_file

    speech = transcribe_file(args.speech)
    return speech.text, speech


def _seed_audio(args: argparse.Namespace, world, scene, config):
    """(the seed's audio (n,) float, its sample rate Hz, the time the seed ends s): `--seed-notes`
    synthesised in the scene, or `--seed-audio` read (ending at `--seed-beats` or the file's end)."""
    import numpy as np

    from cocreation.live import synthesize_seed
    from pipeline.music.transcribe import load_audio

    if args.seed_notes:
        notes, beats = _seed_notes(args.seed_notes)
        audio, seed_end_s, _ = synthesize_seed(notes, beats, world, scene, config, np.random.default_rng([args.scene_seed, 11]))
        return audio, world.physics.audio_rate_hz, seed_end_s
    audio, rate = load_audio(args.seed_audio)
    seed_end_s = config.lead_in_s + args.seed_beats * config.beat_s if args.seed_beats else len(audio) / rate
    if seed_end_s > len(audio) / rate + 1e-9:
        raise ValueError(
            f"--seed-beats {args.seed_beats}: the seed would end at {seed_end_s:.2f} s, after the file's {len(audio) / rate:.2f} s"
        )
    return audio, rate, seed_end_s


def _controller(args: argparse.Namespace, teleop):
    """The scripted expert, or the checkpoint's policy (`--policy NAME --checkpoint RUN`)."""
    from evaluation.controller_spec import ControllerSpec

    if args.policy != "expert" and args.checkpoint is None:
        raise ValueError(f"--policy {args.policy} needs --checkpoint (a trained run)")
    spec = ControllerSpec("expert") if args.policy == "expert" else ControllerSpec("policy", str(args.checkpoint), args.policy)
    spec.validate()
    return spec.build(teleop)


def _write_outputs(out: Path, result, timeline: dict, config) -> None:
    """`heard.wav` (what the microphone heard), `interaction.mid` (both parts), `timeline.json`; each atomically."""
    import soundfile as sf

    from cocreation.live import write_midi
    from infra.atomic import atomic_open, atomic_write_json

    with atomic_open(out / "heard.wav", "wb") as handle:
        sf.write(handle, result.audio, result.sample_rate, format="WAV")
    write_midi(out / "interaction.mid", result.human_notes, result.robot_notes, config.tempo_bpm, config.beat_s)
    atomic_write_json(out / "timeline.json", timeline)


def _print_timeline(timeline: dict) -> None:
    """One line per planned note: when it was planned, called, commanded, started and heard (s), and its outcome."""
    print(
        f"{'note':>4s} {'pitch':>5s} {'planned s':>9s} {'call s':>7s} {'call ms':>7s} {'command s':>9s} {'start s':>7s} {'contact s':>9s} {'error ms':>8s}  outcome"
    )
    for r in timeline["notes"]:
        contact = "-" if r["contact_s"] is None else f"{r['contact_s']:.3f}"
        error = "-" if r["timing_error_s"] is None else f"{r['timing_error_s'] * 1e3:+.0f}"
        print(
            f"{r['note']:4d} {r['pitch']:>5s} {r['planned_s']:9.3f} {r['call_s']:7.3f} {r['call_latency_s'] * 1e3:7.1f} {r['command_s']:9.3f} {r['start_s']:7.3f} "
            f"{contact:>9s} {error:>8s}  {r['reason']}"
        )
