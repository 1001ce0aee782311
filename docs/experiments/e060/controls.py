"""E-060, step 1: the validity controls of session sets, rendered as the study renders them, and
each clip's robot part as heard under one hearing, its brief and its listener features, cached to
JSON (so that listener variants are scored in seconds by `score.py`, without re-rendering or
re-hearing).

Run from the repository root:
  .venv/bin/python docs/experiments/e060/controls.py --bank datasets/anchors --sets default heldout \
      --hearing strike --clips runs/e060/clips --out runs/e060/features-default-heldout-strike.json
"""

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from cocreation.controls import CONTROL_PREFIX
from cocreation.features import features
from cocreation.listeners import ENERGY_GAIN_HEARING, STRIKE_HEARING, robot_part
from cocreation.sessions import load_sessions
from cocreation.study import _clip_stem, brief_of, plan_sessions, render_controls
from copolicy.params import load_params
from pipeline.music.transcribe import load_audio

HEARINGS = {"energy-gain": ENERGY_GAIN_HEARING, "strike": STRIKE_HEARING}


def main() -> None:
    """Render every control of every set's planned sessions and write their features."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--bank", type=Path, required=True, help="an anchor bank (`copolicy anchors build`)")
    parser.add_argument("--sets", nargs="+", required=True, help="session sets (cocreation/session_sets)")
    parser.add_argument("--hearing", choices=sorted(HEARINGS), required=True)
    parser.add_argument("--clips", type=Path, required=True, help="where the control clips are rendered (kept and reused)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    params = load_params(args.params)
    cocreate = params.cocreate
    rows = []
    for name in args.sets:
        planned = plan_sessions(load_sessions(name), params.world, params.teleop, cocreate.planners, args.bank, params.anchors)
        out = args.clips / name
        render_controls(planned, cocreate.controls, params.world, out)
        for p in planned:
            brief = brief_of(p, params.world)
            for control in cocreate.controls:
                audio, rate = load_audio(_clip_stem(out, f"{CONTROL_PREFIX}{control}", p).with_suffix(".flac"))
                heard = robot_part(audio, rate, brief, hearing=HEARINGS[args.hearing])
                rows.append(
                    {
                        "set": name,
                        "session": p.session.id,
                        "planner": p.planner,
                        "kind": p.session.kind,
                        "control": control,
                        "heard": [list(n) for n in heard],
                        "brief": asdict(brief),
                        "features": features(heard, brief),
                    }
                )
        print(f"e060: {name}: {len(planned)} planned sessions, {len(planned) * len(cocreate.controls)} control clips", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"hearing": args.hearing, "sets": args.sets, "clips": rows}, indent=1))


if __name__ == "__main__":
    main()
