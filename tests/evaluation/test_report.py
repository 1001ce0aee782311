import json
import shutil

import pytest

from evaluation.config import EvaluateConfig, LadderConfig, ProbeConfig
from evaluation.controller_spec import ControllerSpec
from evaluation.evaluate import evaluate
from evaluation.ladder import PolicyRung, run_ladder
from evaluation.perception_probe import diagnose_perception


@pytest.mark.heavy
def test_report_renders_every_table_with_n_seeds_and_not_run_rows(
    world_config, teleop_config, ablation_scenarios, tiny_checkpoint, built_dataset, tmp_path, capsys
):
    from copolicy.cli import main

    fast = EvaluateConfig(workers=1, latency_calls=3, latency_warmup=1, bootstrap=100)
    runs = tmp_path / "eval"
    evaluate(
        ControllerSpec("expert"), ablation_scenarios[:2], world_config, teleop_config, runs / "expert" / "default", fast, progress=False
    )
    policy = ControllerSpec("policy", str(tiny_checkpoint))
    # the same checkpoint as GMP on two suites, an ablation variant and a baseline row: paired on the same
    # scenes and seed, ΔAcc is exactly 0
    for row in ("gmp/default", "gmp/ablation", "bc_tokens/default", "gmp_mse/ablation"):
        evaluate(policy, ablation_scenarios[:2], world_config, teleop_config, runs / row / "seed-0", fast, progress=False)
    train = tmp_path / "train" / "gmp"
    train.mkdir(parents=True)
    (train / "0").symlink_to(tiny_checkpoint)
    timing = tmp_path / "timing" / "gmp"  # `copolicy train --timing`: beside the run folder, never in it
    timing.mkdir(parents=True)
    (timing / "0.json").write_text(json.dumps({"policy": "gmp", "seed": 0, "wall_s": 1234.4, "samples_per_s": 56.78}))
    # a data-scaling point (the same checkpoint standing in for a 50 % run); the 100 % point is the gmp row's seed-0 run
    evaluate(
        ControllerSpec("policy", str(tiny_checkpoint)),
        ablation_scenarios[:2],
        world_config,
        teleop_config,
        tmp_path / "scaling" / "gmp-50",
        fast,
        progress=False,
    )
    params = tmp_path / "params.yaml"
    params.write_text(
        json.dumps(
            {
                "train_matrix": {"replicated": {"policies": ["gmp"], "seeds": [0]}, "single": {"policies": ["gmp_mse"], "seeds": [0]}},
                "evaluation_rows": {"gmp": {"policy": "gmp", "checkpoints": "runs/train/gmp", "suites": ["default", "ablation"]}},
                "data_scaling": {"policies": ["gmp"], "train_percent": [50], "seed": 0, "suite": "default"},
            }
        )
    )
    ladder = LadderConfig(suite="ablation", trials=2, rack_errors_m=(0.02,), joint_offsets_rad=(), consistency_scenes=2)
    run_ladder(tmp_path / "ladder", world_config, teleop_config, fast, ladder, (PolicyRung("gmp", str(tiny_checkpoint)),), progress=False)
    probe = diagnose_perception(
        tiny_checkpoint, ablation_scenarios[:2], world_config, teleop_config, ProbeConfig(fit_scenes=8, folds=2), progress=False
    )
    (tmp_path / "perception" / "gmp").mkdir(parents=True)
    (tmp_path / "perception" / "gmp" / "perception.json").write_text(json.dumps(probe))
    out = tmp_path / "reports"
    args = [
        "report",
        "--perception",
        str(tmp_path / "perception"),
        "--params",
        str(params),
        "--eval",
        str(runs),
        "--cocreate",
        str(tmp_path / "none"),
        "--train",
        str(tmp_path / "train"),
        "--timing",
        str(tmp_path / "timing"),
        "--ladder",
        str(tmp_path / "ladder"),
        "--scaling",
        str(tmp_path / "scaling"),
        "--dataset",
        str(built_dataset[0]),
        "--out",
        str(out),
        "--metrics",
        str(tmp_path / "m.json"),
        "--plots",
        str(tmp_path / "plots"),
        "--bootstrap",
        "100",
    ]
    code = main(args)
    assert code == 0 and "report:" in capsys.readouterr().out
    md = (out / "report.md").read_text()
    paired_zero = "| +0.000<br><sub>[+0.000, +0.000] · P(GMP>) 0.50</sub> |"  # GMP − the same checkpoint, paired: exactly 0, P = 1/2
    for text in (
        "Evaluation of chime striking",
        "Ablation study",
        "Error labels",
        "π0.5: not run",
        "GR00T: not run",
        "| 2 × 1 | {0} |",
        "Training (default profile)",
        "| 1234 | 56.8 |",  # the training table's wall s and samples/s, read from the timing file
        "Learnability ladder",
        "Perception diagnostic: did gmp see the target tube?",
        "| random-position | trained family | 2 |",
        "| expert_rack_error_20mm | reference |",
        "| gmp | policy |",
        paired_zero + " 2 × 1 | {0} |",
        "Data scaling (suite `default`, training seed 0)",
        "first 50 % of the training split",
        "| Co-policy GMP (ours; mixture expectation) | 1 | 50 % |",
        "| 2 | 0 |",
        "| GMP Acc > DROID-adapted BC Acc | 0.69 vs 0.47 | ΔAcc +0.000 | [+0.000, +0.000] | 2 scenes × seeds {0} vs {0} | 0.50 [0.50, 0.50] | **unresolved at this n** |",
        "| GMP Acc > Diffusion Policy Acc | 0.69 vs 0.56 | not run |",
        "one training seed: CI covers scenes only",
    ):
        assert text in md, text
    # the claims table opens the report, the tables it draws on follow, the diagnostics come after them
    order = [
        "## Claims of the paper",
        "## Evaluation of chime striking",
        "## Ablation study",
        "## Perception diagnostic",
        "## Error labels",
    ]
    order += ["## Data scaling", "## Learnability ladder", "## Training"]
    assert [md.index(title) for title in order] == sorted(md.index(title) for title in order)
    droid = next(line for line in md.splitlines() if line.startswith("| DROID-adapted BC |"))
    assert paired_zero in droid
    html = (out / "report.html").read_text()
    assert "data:image/png;base64," in html and 'src="figures/' not in html  # self-contained
    assert {p.name for p in (out / "figures").glob("*.png")} >= {
        "per_seed_striking.png",
        "latency.png",
        "success_by_mode.png",
        "error_labels.png",
        "training_curves.png",
        "ladder.png",
        "data_scaling.png",
    }
    metrics = json.loads((tmp_path / "m.json").read_text())
    assert metrics["striking"]["expert"]["acc_a"] == 1.0 and metrics["striking"]["gmp"]["n"] == 2
    assert metrics["striking"]["bc_tokens"]["gmp_minus_acc"] == 0.0 and "gmp_minus_acc" not in metrics["striking"]["expert"]
    assert metrics["ablation"]["gmp_mse"]["delta_acc"] == 0.0 and metrics["ablation"]["gmp_mse"]["delta_acc_ci95"] == [0.0, 0.0]
    n_train = len(json.loads((built_dataset[0] / "meta" / "splits.json").read_text())["episodes"]["train"])
    assert metrics["data_scaling"]["gmp.50pct"]["demos"] == 1 and metrics["data_scaling"]["gmp.100pct"]["demos"] == n_train
    assert metrics["data_scaling"]["gmp.50pct"]["n"] == 2
    assert (tmp_path / "plots" / "striking.csv").read_text().startswith("policy,")
    # a missing scaling point is an error naming it, not a silently shorter curve
    shutil.rmtree(tmp_path / "scaling" / "gmp-50")
    assert main(args) == 2 and "gmp-50/trials.parquet: missing (data_scaling point gmp at 50 %)" in capsys.readouterr().err
    assert (tmp_path / "plots" / "training_curves.csv").read_text().startswith("policy,seed,step,train_loss,val_loss")


def test_report_without_evaluations_is_an_error(tmp_path, capsys):
    from copolicy.cli import main

    assert main(["report", "--eval", str(tmp_path), "--out", str(tmp_path / "r")]) == 2
    assert "no evaluation runs found" in capsys.readouterr().err


def test_latency_bars_say_how_much_faster_gmp_is():
    from evaluation.reporting.figures import latency_label
    from evaluation.reporting.tables import StrikeRow

    def row(name, ms):
        return StrikeRow(name, name, None, (0,), 1e3 / ms, ms)

    assert latency_label(row("diffusion", 500.0), 5.0) == "500.0 ms  (2.0 Hz);  GMP 100.0× faster"
    assert latency_label(row("gmp", 5.0), 5.0) == "5.0 ms  (200.0 Hz)"
    assert latency_label(row("bc_tokens", 2.5), 5.0) == "2.5 ms  (400.0 Hz)"  # a faster baseline gets no ratio
    assert latency_label(row("expert", 50.0), 5.0) == latency_label(row("expert", 50.0), None) == "50.0 ms  (20.0 Hz)"


def test_training_times_come_from_the_timing_files_and_stay_blank_without_them(tmp_path):
    from evaluation.reporting.collect import RunData, read_training
    from evaluation.reporting.tables import training_table

    for seed in (0, 1):
        run = tmp_path / "train" / "gmp" / str(seed)
        run.mkdir(parents=True)
        metrics = {"policy": "gmp", "seed": seed, "steps": 4, "batch_size": 2, "parameters": 10, "final_val_loss": 1.0 + seed}
        (run / "metrics.json").write_text(json.dumps(metrics))
        (run / "curve.csv").write_text("step,train_loss,val_loss,lr\n1,2.0,,0.1\n")
    timing = tmp_path / "timing" / "gmp"
    timing.mkdir(parents=True)
    for seed, wall in ((0, 100.0), (1, 300.0)):
        (timing / f"{seed}.json").write_text(json.dumps({"wall_s": wall, "samples_per_s": wall / 10}))

    def row(timing_root):
        training, curves = read_training(tmp_path / "train", timing_root)
        return training_table(RunData(evals=[], training=training, curves=curves))[0]

    assert (row(tmp_path / "timing")["wall_s"], row(tmp_path / "timing")["samples_per_s"]) == (200.0, 20.0)
    (timing / "1.json").unlink()  # one seed without its timing: no mean over the other alone
    assert row(tmp_path / "timing")["wall_s"] is None and row(None)["wall_s"] is None and row(None)["val_loss_mean"] == 1.5
