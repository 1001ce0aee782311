"""`copolicy scenarios` (expand a suite file) and `copolicy evaluate` (closed-loop striking)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from copolicy.options import add_force_option, add_params_options, positive_int


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy scenarios` and `copolicy evaluate`."""
    s = sub.add_parser(
        "scenarios",
        help="expand a scenario suite into fully specified trials (JSON)",
        description="Draw every trial of a suite (built-in name or YAML/JSON file) from its seed and write them to --out.",
    )
    s.add_argument("--suite", required=True, help="built-in suite (default, ablation, generalisation) or a suite file")
    s.add_argument("--out", type=Path, required=True)
    add_params_options(s)
    s.set_defaults(handler=run_scenarios)

    e = sub.add_parser(
        "evaluate",
        help="closed-loop striking evaluation of a checkpoint or the scripted expert",
        description="Per trial: pre-action frame, one timed policy call, execution in the simulator, contacts, audio, "
        "transcription; writes trials.parquet, audio/, metrics.json (Acc_a, Acc_t, Acc with bootstrap 95%% CIs, Freq). "
        "--row NAME runs a whole row of params.yaml's evaluation_rows (every seed x suite).",
    )
    who = e.add_mutually_exclusive_group(required=True)
    who.add_argument("--checkpoint", type=Path, help="a `copolicy train` output directory (or its model/)")
    who.add_argument("--expert", action="store_true", help="the scripted expert (ground-truth upper reference)")
    who.add_argument("--row", help="a row of evaluation_rows in params.yaml, or 'expert'")
    e.add_argument("--policy", help="registry variant of the checkpoint's policy, e.g. diffusion_ddim10")
    what = e.add_mutually_exclusive_group()
    what.add_argument("--suite", help="built-in suite name or a suite file (expanded on the fly)")
    what.add_argument("--scenarios", type=Path, help="an expanded scenarios file from `copolicy scenarios`")
    e.add_argument("--scenarios-dir", type=Path, default=Path("runs/scenarios"), help="with --row: where <suite>.json files are")
    e.add_argument("--trials", type=positive_int, help="evaluate only the first N trials")
    e.add_argument("--workers", type=positive_int)
    e.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the trials as Ray tasks on this cluster (e.g. auto, ray://head:10001); overrides evaluate.ray_address",
    )
    e.add_argument("--out", type=Path, required=True)
    add_params_options(e)
    add_force_option(e)
    e.add_argument("--no-progress", action="store_true")
    e.set_defaults(handler=run_evaluate)


def _suite_scenarios(suite_arg: str, params, max_trials: int | None = None):
    from evaluation.scenarios import expand, load_suite

    suite = load_suite(suite_arg).limited(params.evaluate.max_trials_per_group)
    return suite, expand(suite, params.world, params.teleop, max_trials)


def scenarios_from_args(suite_arg: str | None, path: Path | None, params, trials: int | None = None) -> tuple[str, list]:
    """(suite name, trials) of a command's `--scenarios FILE` or else `--suite NAME|FILE`
    (expanded with `params`), the first `trials` only when given."""
    from evaluation.scenarios import read_scenarios

    if path is not None:
        name, scenarios = read_scenarios(path)
    elif suite_arg is not None:
        suite, scenarios = _suite_scenarios(suite_arg, params, trials)
        name = suite.name
    else:
        raise ValueError("give --suite NAME|FILE or --scenarios FILE")
    return name, scenarios[:trials] if trials else scenarios


def run_scenarios(args: argparse.Namespace) -> int:
    """`copolicy scenarios`: a suite's scenario list into --out."""
    from copolicy.params import params_from_args
    from evaluation.scenarios import write_scenarios

    params = params_from_args(args)
    suite, scenarios = _suite_scenarios(args.suite, params)
    write_scenarios(args.out, suite, scenarios)
    groups = ", ".join(f"{g.name} {g.trials}" for g in suite.groups)
    print(f"scenarios: {suite.name} seed {suite.seed}: {len(scenarios)} trials ({groups}) -> {args.out}")
    return 0


def _summary(metrics: dict, out: Path) -> str:
    lat = metrics["latency"]
    return (
        f"evaluate: {metrics['controller']} on {metrics['suite']} (n={metrics['n']}): Acc_a {metrics['acc_a']['mean']:.3f}, "
        f"Acc_t {metrics['acc_t']['mean']:.3f}, Acc {metrics['acc']['mean']:.3f}, Freq {lat['freq_hz']:.1f} Hz "
        f"(median {lat['median_ms']:.1f} ms, {lat['threads']} thread) -> {out}"
    )


def run_evaluate(args: argparse.Namespace) -> int:
    """`copolicy evaluate`: one checkpoint (or an evaluation row's, or the expert) on a suite, resumable, and its
    metrics line."""
    from copolicy.params import params_from_args
    from evaluation.controller_spec import ControllerSpec
    from evaluation.evaluate import evaluate
    from infra.outputs import own_output
    from training.registry import policy_spec

    params = params_from_args(args)
    config = params.evaluate if args.workers is None else dataclasses.replace(params.evaluate, workers=args.workers)
    if args.ray:
        config = dataclasses.replace(config, ray_address=args.ray)

    if args.row is None:
        spec = ControllerSpec("expert") if args.expert else ControllerSpec("policy", str(args.checkpoint), args.policy)
        _, scenarios = scenarios_from_args(args.suite, args.scenarios, params, args.trials)
        metrics = evaluate(spec, scenarios, params.world, params.teleop, args.out, config, not args.no_progress, force=args.force)
        print(_summary(metrics, args.out))
        return 0
    if args.row == "expert":
        jobs = [(ControllerSpec("expert"), suite, args.out / suite, {"seed": None}) for suite in params.scenario_suites]
    elif args.row in params.evaluation_rows:
        row = params.evaluation_rows[args.row]
        jobs = [
            (
                ControllerSpec("policy", str(Path(row.checkpoints) / str(seed)), row.policy),
                suite,
                args.out / suite / f"seed-{seed}",
                {"seed": seed},
            )
            for suite in row.suites
            for seed in params.train_matrix.seeds_of(policy_spec(row.policy).trained_as)
        ]
    else:
        raise ValueError(f"--row {args.row!r}: not in evaluation_rows {sorted(params.evaluation_rows)} (or 'expert')")
    own_output(
        args.out, "evaluate", inputs=[args.scenarios_dir], force=args.force
    )  # the row's folder holds one evaluate output per suite and seed
    for spec, suite, out, extra in jobs:
        _, scenarios = scenarios_from_args(None, args.scenarios_dir / f"{suite}.json", params, args.trials)
        metrics = evaluate(spec, scenarios, params.world, params.teleop, out, config, not args.no_progress, {"row": args.row, **extra})
        print(_summary(metrics, out), file=sys.stdout)
    return 0
