import numpy as np
import pytest

from copolicy.cli import build_parser, main
from copolicy.params import load_params, resolve_params
from infra.config_loading import ConfigError
from pipeline.sim.constraints import CONSTRAINT_DIM, constraint_names, estimate_constraints


def test_repo_params_load_for_every_profile():
    sizes = {p: load_params("params.yaml", p).collect.episodes for p in ("smoke", "default", "paper")}
    assert sizes["smoke"] < sizes["paper"] == 350  # the paper's demonstration count
    assert sizes["default"] >= 500  # the measured data-scaling curve (README, Learning to strike)
    # profiles select sizes only: the world is the same
    assert load_params("params.yaml", "smoke").world == load_params("params.yaml", "paper").world


def test_repo_train_matrix_trains_every_checkpoint_the_pipeline_reads():
    from training.registry import POLICIES, policy_spec

    params = load_params("params.yaml")
    m = params.train_matrix
    assert set(m.replicated.policies) | set(m.single.policies) <= set(POLICIES)
    assert len(m.seeds_of("gmp")) >= 3  # the headline comparison: n >= 300 on the default suite over 3 seeds
    for name, row in params.evaluation_rows.items():
        assert row.checkpoints == f"runs/train/{policy_spec(row.policy).trained_as}", name
        m.seeds_of(policy_spec(row.policy).trained_as)  # raises when untrained
    for path in params.ladder.policies.values():
        policy, seed = path.split("/")[-2:]
        assert int(seed) in m.seeds_of(policy), path
    for policy in set(params.cocreate.policies) - {"expert"}:
        assert params.cocreate.checkpoint_seed in m.seeds_of(policy), policy
    with pytest.raises(ValueError, match="'gmp_joints' is not trained"):
        m.seeds_of("gmp_joints")
    # the data-scaling curve: GMP and a baseline, each point's 100 % run in the matrix (checked on load)
    assert "gmp" in params.data_scaling.policies and len(params.data_scaling.policies) >= 2


@pytest.mark.parametrize(
    "raw, message",
    [
        ({"world": {"rack": {"notez": ["C4"]}}}, r"world\.rack: unknown key\(s\) \['notez'\]"),
        ({"collect": {"episodes": "many"}}, r"collect\.episodes: expected an integer"),
        ({"collect": {"episodes": 0}}, r"episodes must be >= 1"),
        ({"world": {"rack": {"notes": ["E4", "C4"]}}}, r"strictly ascending"),
        ({"world": {"rack": {"notes": ["C4", "X9"]}}}, r"'X9'"),
        ({"world": {"physics": {"control_hz": 30.0}}}, r"whole number of physics steps"),
        ({"world": {"camera": {"position_m": [0, 0]}}}, r"camera\.position_m: expected 3 values"),
        ({"teleop": {"modes": ["front", "kick"]}}, r"unknown strike mode"),
        ({"surprise": 1}, r"unknown key\(s\) \['surprise'\]"),
        ({"train_matrix": {"single": {"policies": ["gmp"]}}}, r"\['gmp'\] are in both replicated and single"),
        ({"train_matrix": {"replicated": {"seeds": []}}}, r"train_matrix\.replicated: seeds: expected at least one seed"),
        (
            {"data_scaling": {"policies": ["gmp"], "train_percent": [50, 100]}},
            r"data_scaling: train_percent: expected distinct shares in \[1, 99\]",
        ),
        ({"data_scaling": {"policies": ["gmp"]}}, r"data_scaling: expected an evaluation row 'gmp'"),
        ({"data_scaling": {"policies": ["gmp"], "seed": 5}}, r"'gmp' is not trained with seed 5"),
        ({"data_scaling": {"policies": ["bc_resnet"]}}, r"'bc_resnet' is not trained"),
        (
            {
                "data_scaling": {"policies": ["gmp"], "suite": "nope"},
                "evaluation_rows": {"gmp": {"policy": "gmp", "checkpoints": "runs/train/gmp"}},
            },
            r"data_scaling\.suite 'nope' is not in scenario_suites",
        ),
    ],
)
def test_bad_params_name_the_field(raw, message):
    with pytest.raises(ConfigError, match=message):
        resolve_params(raw, source="test.yaml")


def test_unknown_profile_and_missing_file():
    with pytest.raises(ConfigError, match="profile 'huge'"):
        resolve_params({}, "huge")
    with pytest.raises(ConfigError, match="nope.yaml: file not found"):
        load_params("nope.yaml")


def test_cli_lists_subcommands_and_documents_units(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--help"])
    assert "collect" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        build_parser().parse_args(["collect", "--help"])
    text = capsys.readouterr().out
    assert "--episodes" in text and "rad" in text and "N·s" in text


def test_cli_reports_bad_params_with_exit_code_2(tmp_path, capsys):
    bad = tmp_path / "params.yaml"
    bad.write_text("collect:\n  episodes: lots\n")
    assert main(["collect", "--out", str(tmp_path / "o"), "--params", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "collect.episodes" in err


def test_constraint_vector_layout():
    names = constraint_names()
    assert len(names) == CONSTRAINT_DIM == 43
    c = estimate_constraints(5, {"left": [1, 1, 1, 0, 0], "right": [0, 1, 1, 1, 1]}, (2,), (4,), "right", 150.0)
    named = dict(zip(names, c))
    assert named["tube2.occluded"] == 1 and named["tube4.vibrating"] == 1 and named["tube3.reachable_left"] == 0
    assert named["tube5.present"] == 0 and named["hand_right"] == 1 and named["hand_left"] == 0
    assert named["tempo_limit_bpm"] == 150.0 and c.dtype == np.float32
    with pytest.raises(ValueError, match="hand"):
        estimate_constraints(5, {"left": [1] * 5, "right": [1] * 5}, (), (), "both", 120.0)
