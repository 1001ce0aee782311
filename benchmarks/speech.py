"""Spoken instructions: how many survive offline recognition.

Speaks every instruction of the built-in session files (cocreation/session_sets/*.yaml, 32 texts)
in four voices (espeak-ng and flite, two each), dry and in a simulated room (reverberation + pink noise at
15 dB SNR), transcribes each with `SpeechRecognizer`, and prints per (voice, room): the share
of utterances whose planned intent and style (unanchored planner, or anchored with --bank) equal
those planned from the text, and the word error rate of the used, the vocabulary and the open
transcripts. `--fallback-sweep` also prints the recovery at other fallback thresholds (applied to the same
decodes) on the
`check` and `check2` sets (the threshold's selection data; `default` and `heldout` are reported
apart). Numbers only; no thresholds.

Run: `.venv/bin/python benchmarks/speech.py [--bank datasets/anchors] [--json out.json]`.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("HF_HUB_OFFLINE", "1")

from cocreation.anchors.bank import AnchorBank
from cocreation.planner.parsers import AnchoredParser, UnanchoredParser
from cocreation.sessions import load_sessions
from cocreation.speech.evaluate import as_dicts, evaluate_utterances, summarize
from cocreation.speech.recognize import SpeechRecognizer
from cocreation.speech.synthesize import VOICES
from copolicy.params import load_params

SELECTION_SETS = ("check", "check2")
REPORTED_SETS = ("default", "heldout")


def _table(rows: list[dict], title: str) -> None:
    print(f"\n{title}")
    print(
        f"{'voice':<13s} {'room':<5s} {'n':>3s} {'intent+style':>12s} {'intent':>7s} {'style':>6s} {'(vocab)':>7s} {'(open)':>6s} {'WER':>5s} {'WER vocab':>9s} {'WER open':>8s} {'open used':>9s}"
    )
    for r in rows:
        print(
            f"{r['voice']:<13s} {str(r['room']):<5s} {r['n']:3d} {r['recovered']:12.2f} {r['intent_recovered']:7.2f} {r['style_recovered']:6.2f} "
            f"{r['recovered_vocabulary']:7.2f} {r['recovered_open']:6.2f} {r['wer']:5.2f} {r['wer_vocabulary']:9.2f} {r['wer_open']:8.2f} {r['open_share']:9.2f}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bank", help="anchor bank folder: plan with the anchored planner (default: unanchored)")
    ap.add_argument("--fallback-below", type=float, default=1e-5)
    ap.add_argument("--fallback-sweep", action="store_true")
    ap.add_argument("--json", help="also write every utterance's result here")
    args = ap.parse_args()
    params = load_params("params.yaml")
    parser = AnchoredParser(AnchorBank.load(args.bank, params.anchors)) if args.bank else UnanchoredParser()
    texts = {name: [s.instruction for s in load_sessions(name).sessions] for name in SELECTION_SETS + REPORTED_SETS}
    recognizer = SpeechRecognizer(args.fallback_below)
    start = time.perf_counter()
    results = {
        name: evaluate_utterances(t, VOICES, (False, True), parser, recognizer, params.world.rack.notes) for name, t in texts.items()
    }
    n = sum(len(r) for r in results.values())
    print(
        f"speech: {n} utterances ({len(VOICES)} voices x dry/room) in {time.perf_counter() - start:.1f} s, planner {parser.name}, fallback below {args.fallback_below:g}"
    )
    fb = args.fallback_below
    _table(
        summarize([r for s in REPORTED_SETS for r in results[s]], fb),
        f"reported sets {REPORTED_SETS} ({sum(len(texts[s]) for s in REPORTED_SETS)} texts)",
    )
    _table(
        summarize([r for s in SELECTION_SETS for r in results[s]], fb),
        f"selection sets {SELECTION_SETS} ({sum(len(texts[s]) for s in SELECTION_SETS)} texts)",
    )
    _table(summarize([r for rs in results.values() for r in rs], fb), f"all {sum(len(t) for t in texts.values())} texts")
    if args.fallback_sweep:
        print("\nfallback threshold on the selection sets (recovery, dry / room):")
        for threshold in (0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1.1):
            rows = summarize([r for s in SELECTION_SETS for r in results[s]], threshold)
            dry = [r["recovered"] for r in rows if not r["room"]]
            room = [r["recovered"] for r in rows if r["room"]]
            print(f"  {threshold:g}: {sum(dry) / len(dry):.2f} / {sum(room) / len(room):.2f}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({name: as_dicts(r) for name, r in results.items()}, handle, indent=1)


if __name__ == "__main__":
    main()
