# The pipeline: one `copolicy` subcommand a stage. The project-source part of every stage's `deps`
# (copolicy/, pipeline/, training/, evaluation/) is generated from the import graph of the stage's
# command by `make deps` (copolicy/stage_deps.py) and checked by tests/copolicy/test_stage_deps.py;
# edit the other deps (datasets, runs, checkpoints) here by hand.
stages:
  collect:
    foreach: ${collect.shards}
    do:
      cmd: copolicy collect --params params.yaml --shard ${item} --out datasets/raw/shard-${item}
      deps:
        - cocreation/__init__.py
        - cocreation/anchors/__init__.py
        - cocreation/anchors/config.py
        - cocreation/anchors/styles.py
        - cocreation/config.py
        - copolicy/__init__.py
        - copolicy/cli.py
        - copolicy/commands/__init__.py
        - copolicy/commands/collect.py
        - copolicy/options.py
        - copolicy/params.py
        - evaluation/__init__.py
        - evaluation/config.py
        - infra/__init__.py
        - infra/atomic.py
        - infra/config_loading.py
        - infra/outputs.py
        - pipeline/__init__.py
        - pipeline/dataset/__init__.py
        - pipeline/dataset/config.py
        - pipeline/music/__init__.py
        - pipeline/music/pitch.py
        - pipeline/music/plan.py
        - pipeline/record
        - pipeline/sim
        - pipeline/teleop
        - training/__init__.py
        - training/config.py
      params:
        - profile
        - profiles
        - collect
        - world
        - teleop
      outs:
        - datasets/raw/shard-${item}

  build:
    cmd: copolicy build --params params.yaml --raw datasets/raw --out datasets/chime
    deps:
      - datasets/raw
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/dataset.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/outputs.py
      - pipeline/__init__.py
      - pipeline/dataset
      - pipeline/music/__init__.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training/__init__.py
      - training/config.py
    params:
      - build
    outs:
      - datasets/chime

  perception:
    cmd: copolicy perception --params params.yaml --out datasets/perception --no-progress
    deps:
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/dataset.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/outputs.py
      - pipeline/__init__.py
      - pipeline/dataset
      - pipeline/music/__init__.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training/__init__.py
      - training/config.py
    params:
      - profile
      - profiles
      - perception
      - world
      - teleop
      - build.vcodec
    outs:
      - datasets/perception

  anchors:
    cmd: copolicy anchors build --params params.yaml --out datasets/anchors
    deps:
      - cocreation/__init__.py
      - cocreation/anchors
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/anchors.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/onnx_runtime.py
      - infra/outputs.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/music/__init__.py
      - pipeline/music/pitch.py
      - pipeline/music/structured_plan.py
      - pipeline/sim/__init__.py
      - pipeline/sim/config.py
      - pipeline/teleop/__init__.py
      - pipeline/teleop/config.py
      - pipeline/teleop/modes.py
      - training/__init__.py
      - training/config.py
    params:
      - profile
      - profiles
      - anchors
      - world.rack.notes
    outs:
      - datasets/anchors

  train:
    matrix:
      policy: ${train_matrix.replicated.policies}
      seed: ${train_matrix.replicated.seeds}
    cmd: copolicy train --params params.yaml --policy ${item.policy} --seed ${item.seed} --dataset datasets/chime --perception datasets/perception --out runs/train/${item.policy}/${item.seed} --timing runs/timing/train/${item.policy}/${item.seed}.json --no-progress
    deps:
      - datasets/chime
      - datasets/perception
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/train.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/onnx_runtime.py
      - infra/outputs.py
      - infra/ray_cluster.py
      - infra/resume_store.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music/__init__.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training
    params:
      - profile
      - profiles
      - train
    outs:
      - runs/train/${item.policy}/${item.seed}
    metrics:  # this run's wall time and samples/s: outside the run folder, which the stages downstream read
      - runs/timing/train/${item.policy}/${item.seed}.json:
          cache: false

  train_single:
    matrix:
      policy: ${train_matrix.single.policies}
      seed: ${train_matrix.single.seeds}
    cmd: copolicy train --params params.yaml --policy ${item.policy} --seed ${item.seed} --dataset datasets/chime --perception datasets/perception --out runs/train/${item.policy}/${item.seed} --timing runs/timing/train/${item.policy}/${item.seed}.json --no-progress
    deps:
      - datasets/chime
      - datasets/perception
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/train.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/onnx_runtime.py
      - infra/outputs.py
      - infra/ray_cluster.py
      - infra/resume_store.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music/__init__.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training
    params:
      - profile
      - profiles
      - train
    outs:
      - runs/train/${item.policy}/${item.seed}
    metrics:  # this run's wall time and samples/s: outside the run folder, which the stages downstream read
      - runs/timing/train/${item.policy}/${item.seed}.json:
          cache: false

  train_scaling:
    matrix:
      policy: ${data_scaling.policies}
      percent: ${data_scaling.train_percent}
    cmd: copolicy train --params params.yaml --policy ${item.policy} --seed ${data_scaling.seed} --train-percent ${item.percent} --dataset datasets/chime --perception datasets/perception --out runs/scaling/${item.policy}-${item.percent} --timing runs/timing/scaling/${item.policy}-${item.percent}.json --no-progress
    deps:
      - datasets/chime
      - datasets/perception
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/train.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/onnx_runtime.py
      - infra/outputs.py
      - infra/ray_cluster.py
      - infra/resume_store.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music/__init__.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training
    params:
      - profile
      - profiles
      - train
    outs:
      - runs/scaling/${item.policy}-${item.percent}
    metrics:
      - runs/timing/scaling/${item.policy}-${item.percent}.json:
          cache: false

  scenarios:
    foreach: ${scenario_suites}
    do:
      cmd: copolicy scenarios --params params.yaml --suite ${item} --out runs/scenarios/${item}.json
      deps:
        - cocreation/__init__.py
        - cocreation/anchors/__init__.py
        - cocreation/anchors/config.py
        - cocreation/anchors/styles.py
        - cocreation/config.py
        - copolicy/__init__.py
        - copolicy/cli.py
        - copolicy/commands/__init__.py
        - copolicy/commands/evaluate.py
        - copolicy/options.py
        - copolicy/params.py
        - evaluation/__init__.py
        - evaluation/config.py
        - evaluation/controller_spec.py
        - evaluation/controllers.py
        - evaluation/errors.py
        - evaluation/evaluate.py
        - evaluation/metrics.py
        - evaluation/perturbed_expert.py
        - evaluation/ray_trials.py
        - evaluation/rollout.py
        - evaluation/scenarios.py
        - evaluation/strike_mode.py
        - evaluation/suites
        - evaluation/trial_row.py
        - evaluation/trial_worker.py
        - evaluation/worker_pool.py
        - infra/__init__.py
        - infra/atomic.py
        - infra/config_loading.py
        - infra/outputs.py
        - infra/ray_cluster.py
        - infra/resume_store.py
        - pipeline/__init__.py
        - pipeline/dataset/__init__.py
        - pipeline/dataset/config.py
        - pipeline/dataset/layout.py
        - pipeline/dataset/perception.py
        - pipeline/music/__init__.py
        - pipeline/music/instrument.py
        - pipeline/music/pitch.py
        - pipeline/music/plan.py
        - pipeline/music/strike_hearing.py
        - pipeline/music/strikes.py
        - pipeline/music/transcribe.py
        - pipeline/music/tuning.py
        - pipeline/record/__init__.py
        - pipeline/record/mcap_io.py
        - pipeline/record/schemas.py
        - pipeline/sim
        - pipeline/teleop
        - training/__init__.py
        - training/augment.py
        - training/checkpoints.py
        - training/config.py
        - training/data.py
        - training/ema.py
        - training/policies
        - training/registry.py
        - training/trainer.py
      params:
        - profile
        - profiles
        - world
        - teleop
        - evaluate.max_trials_per_group
      outs:
        - runs/scenarios/${item}.json

  evaluate:
    foreach: ${evaluation_rows}
    do:
      cmd: copolicy evaluate --params params.yaml --row ${key} --out runs/eval/${key} --no-progress
      deps:
        - ${item.checkpoints}
        - runs/scenarios/default.json
        - runs/scenarios/ablation.json
        - runs/scenarios/generalisation.json
        - cocreation/__init__.py
        - cocreation/anchors/__init__.py
        - cocreation/anchors/config.py
        - cocreation/anchors/styles.py
        - cocreation/config.py
        - copolicy/__init__.py
        - copolicy/cli.py
        - copolicy/commands/__init__.py
        - copolicy/commands/evaluate.py
        - copolicy/options.py
        - copolicy/params.py
        - evaluation/__init__.py
        - evaluation/config.py
        - evaluation/controller_spec.py
        - evaluation/controllers.py
        - evaluation/errors.py
        - evaluation/evaluate.py
        - evaluation/metrics.py
        - evaluation/perturbed_expert.py
        - evaluation/ray_trials.py
        - evaluation/rollout.py
        - evaluation/scenarios.py
        - evaluation/strike_mode.py
        - evaluation/suites
        - evaluation/trial_row.py
        - evaluation/trial_worker.py
        - evaluation/worker_pool.py
        - infra/__init__.py
        - infra/atomic.py
        - infra/config_loading.py
        - infra/outputs.py
        - infra/ray_cluster.py
        - infra/resume_store.py
        - pipeline/__init__.py
        - pipeline/dataset/__init__.py
        - pipeline/dataset/config.py
        - pipeline/dataset/layout.py
        - pipeline/dataset/perception.py
        - pipeline/music/__init__.py
        - pipeline/music/instrument.py
        - pipeline/music/pitch.py
        - pipeline/music/plan.py
        - pipeline/music/strike_hearing.py
        - pipeline/music/strikes.py
        - pipeline/music/transcribe.py
        - pipeline/music/tuning.py
        - pipeline/record/__init__.py
        - pipeline/record/mcap_io.py
        - pipeline/record/schemas.py
        - pipeline/sim
        - pipeline/teleop
        - training/__init__.py
        - training/augment.py
        - training/checkpoints.py
        - training/config.py
        - training/data.py
        - training/ema.py
        - training/policies
        - training/registry.py
        - training/trainer.py
      params:
        - profile
        - profiles
        - evaluate
        - world
        - teleop
        - train_matrix
      outs:
        - runs/eval/${key}

  evaluate_scaling:
    matrix:
      policy: ${data_scaling.policies}
      percent: ${data_scaling.train_percent}
    cmd: copolicy evaluate --params params.yaml --checkpoint runs/scaling/${item.policy}-${item.percent} --scenarios runs/scenarios/${data_scaling.suite}.json --out runs/eval_scaling/${item.policy}-${item.percent} --no-progress
    deps:
      - runs/scaling/${item.policy}-${item.percent}
      - runs/scenarios/${data_scaling.suite}.json
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/evaluate.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - evaluation/controller_spec.py
      - evaluation/controllers.py
      - evaluation/errors.py
      - evaluation/evaluate.py
      - evaluation/metrics.py
      - evaluation/perturbed_expert.py
      - evaluation/ray_trials.py
      - evaluation/rollout.py
      - evaluation/scenarios.py
      - evaluation/strike_mode.py
      - evaluation/suites
      - evaluation/trial_row.py
      - evaluation/trial_worker.py
      - evaluation/worker_pool.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/outputs.py
      - infra/ray_cluster.py
      - infra/resume_store.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music/__init__.py
      - pipeline/music/instrument.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/music/strike_hearing.py
      - pipeline/music/strikes.py
      - pipeline/music/transcribe.py
      - pipeline/music/tuning.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training/__init__.py
      - training/augment.py
      - training/checkpoints.py
      - training/config.py
      - training/data.py
      - training/ema.py
      - training/policies
      - training/registry.py
      - training/trainer.py
    params:
      - profile
      - profiles
      - evaluate
      - world
      - teleop
    outs:
      - runs/eval_scaling/${item.policy}-${item.percent}

  evaluate_expert:
    cmd: copolicy evaluate --params params.yaml --row expert --out runs/eval/expert --no-progress
    deps:
      - runs/scenarios/default.json
      - runs/scenarios/ablation.json
      - runs/scenarios/generalisation.json
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/evaluate.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - evaluation/controller_spec.py
      - evaluation/controllers.py
      - evaluation/errors.py
      - evaluation/evaluate.py
      - evaluation/metrics.py
      - evaluation/perturbed_expert.py
      - evaluation/ray_trials.py
      - evaluation/rollout.py
      - evaluation/scenarios.py
      - evaluation/strike_mode.py
      - evaluation/suites
      - evaluation/trial_row.py
      - evaluation/trial_worker.py
      - evaluation/worker_pool.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/outputs.py
      - infra/ray_cluster.py
      - infra/resume_store.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music/__init__.py
      - pipeline/music/instrument.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/music/strike_hearing.py
      - pipeline/music/strikes.py
      - pipeline/music/transcribe.py
      - pipeline/music/tuning.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training/__init__.py
      - training/augment.py
      - training/checkpoints.py
      - training/config.py
      - training/data.py
      - training/ema.py
      - training/policies
      - training/registry.py
      - training/trainer.py
    params:
      - profile
      - profiles
      - evaluate
      - world
      - teleop
    outs:
      - runs/eval/expert

  cocreate:
    cmd: copolicy cocreate --params params.yaml --bank datasets/anchors --out runs/cocreate --no-progress
    deps:
      - datasets/anchors
      - runs/train/gmp/0
      - runs/train/diffusion/0
      - runs/train/bc_resnet/0
      - runs/train/bc_tokens/0
      - runs/train/gp2e/0
      - cocreation/__init__.py
      - cocreation/anchors
      - cocreation/claims.py
      - cocreation/config.py
      - cocreation/controls.py
      - cocreation/features.py
      - cocreation/hearing.py
      - cocreation/hearing_bench.py
      - cocreation/listeners.py
      - cocreation/perform.py
      - cocreation/planner/__init__.py
      - cocreation/planner/parsers.py
      - cocreation/planner/prompt.py
      - cocreation/planner/request.py
      - cocreation/planner/variation.py
      - cocreation/ratings/__init__.py
      - cocreation/ratings/aggregate.py
      - cocreation/ratings/schemas.py
      - cocreation/ratings/served_audio.py
      - cocreation/ratings/study.py
      - cocreation/session_sets
      - cocreation/sessions.py
      - cocreation/speech/__init__.py
      - cocreation/speech/recognize.py
      - cocreation/speech/vocabulary.py
      - cocreation/study.py
      - cocreation/validity.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/cocreate.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - evaluation/controller_spec.py
      - evaluation/controllers.py
      - evaluation/errors.py
      - evaluation/perturbed_expert.py
      - evaluation/rollout.py
      - evaluation/scenarios.py
      - evaluation/strike_mode.py
      - evaluation/suites
      - evaluation/trial_row.py
      - evaluation/worker_pool.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/onnx_runtime.py
      - infra/outputs.py
      - infra/resume_store.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training/__init__.py
      - training/augment.py
      - training/checkpoints.py
      - training/config.py
      - training/data.py
      - training/ema.py
      - training/policies
      - training/registry.py
      - training/trainer.py
    params:
      - profile
      - profiles
      - cocreate
      - evaluate.rollout
      - world
      - teleop
      - anchors
    outs:
      - runs/cocreate

  ladder:
    cmd: copolicy diagnose ladder --params params.yaml --out runs/ladder --no-progress
    deps:
      - runs/train/gmp/0
      - runs/train/bc_resnet/0
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/ladder.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - evaluation/controller_spec.py
      - evaluation/controllers.py
      - evaluation/errors.py
      - evaluation/evaluate.py
      - evaluation/ladder.py
      - evaluation/metrics.py
      - evaluation/perturbed_expert.py
      - evaluation/ray_trials.py
      - evaluation/rollout.py
      - evaluation/scenarios.py
      - evaluation/strike_mode.py
      - evaluation/suites
      - evaluation/trial_row.py
      - evaluation/trial_worker.py
      - evaluation/worker_pool.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/outputs.py
      - infra/ray_cluster.py
      - infra/resume_store.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music/__init__.py
      - pipeline/music/instrument.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/music/strike_hearing.py
      - pipeline/music/strikes.py
      - pipeline/music/transcribe.py
      - pipeline/music/tuning.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training/__init__.py
      - training/augment.py
      - training/checkpoints.py
      - training/config.py
      - training/data.py
      - training/ema.py
      - training/policies
      - training/registry.py
      - training/trainer.py
    params:
      - profile
      - profiles
      - ladder
      - evaluate
      - world
      - teleop
    outs:
      - runs/ladder

  diagnose_perception:
    foreach: ${perception_probe.checkpoints}
    do:
      cmd: copolicy diagnose perception --params params.yaml --checkpoint ${item} --scenarios runs/scenarios/generalisation.json --out runs/diagnose/perception/${key} --no-progress
      deps:
        - ${item}
        - runs/scenarios/generalisation.json
        - cocreation/__init__.py
        - cocreation/anchors/__init__.py
        - cocreation/anchors/config.py
        - cocreation/anchors/styles.py
        - cocreation/config.py
        - copolicy/__init__.py
        - copolicy/cli.py
        - copolicy/commands/__init__.py
        - copolicy/commands/evaluate.py
        - copolicy/commands/perception_probe.py
        - copolicy/options.py
        - copolicy/params.py
        - evaluation/__init__.py
        - evaluation/config.py
        - evaluation/controller_spec.py
        - evaluation/controllers.py
        - evaluation/errors.py
        - evaluation/evaluate.py
        - evaluation/metrics.py
        - evaluation/openloop.py
        - evaluation/perception_probe.py
        - evaluation/perturbed_expert.py
        - evaluation/ray_trials.py
        - evaluation/reporting/__init__.py
        - evaluation/reporting/collect.py
        - evaluation/reporting/tables.py
        - evaluation/rollout.py
        - evaluation/scenarios.py
        - evaluation/seed_stats.py
        - evaluation/strike_mode.py
        - evaluation/suites
        - evaluation/trial_row.py
        - evaluation/trial_worker.py
        - evaluation/worker_pool.py
        - infra/__init__.py
        - infra/atomic.py
        - infra/config_loading.py
        - infra/outputs.py
        - infra/ray_cluster.py
        - infra/resume_store.py
        - pipeline/__init__.py
        - pipeline/dataset/__init__.py
        - pipeline/dataset/config.py
        - pipeline/dataset/layout.py
        - pipeline/dataset/perception.py
        - pipeline/music/__init__.py
        - pipeline/music/instrument.py
        - pipeline/music/pitch.py
        - pipeline/music/plan.py
        - pipeline/music/strike_hearing.py
        - pipeline/music/strikes.py
        - pipeline/music/transcribe.py
        - pipeline/music/tuning.py
        - pipeline/record/__init__.py
        - pipeline/record/mcap_io.py
        - pipeline/record/schemas.py
        - pipeline/sim
        - pipeline/teleop
        - training/__init__.py
        - training/augment.py
        - training/checkpoints.py
        - training/config.py
        - training/data.py
        - training/ema.py
        - training/policies
        - training/registry.py
        - training/trainer.py
      params:
        - profile
        - profiles
        - perception_probe
        - world
      outs:
        - runs/diagnose/perception/${key}

  report:
    cmd: copolicy report --params params.yaml --eval runs/eval --cocreate runs/cocreate --train runs/train --timing runs/timing/train --ladder runs/ladder --perception runs/diagnose/perception --scaling runs/eval_scaling --dataset datasets/chime --out evaluation/reports --metrics evaluation/report_metrics.json --plots evaluation/report_plots
    deps:
      - runs/eval
      - runs/eval_scaling
      - datasets/chime/meta/splits.json
      - runs/cocreate
      - runs/train
      - runs/timing/train
      - runs/ladder
      - runs/diagnose/perception
      - cocreation/__init__.py
      - cocreation/anchors/__init__.py
      - cocreation/anchors/config.py
      - cocreation/anchors/styles.py
      - cocreation/config.py
      - copolicy/__init__.py
      - copolicy/cli.py
      - copolicy/commands/__init__.py
      - copolicy/commands/report.py
      - copolicy/options.py
      - copolicy/params.py
      - evaluation/__init__.py
      - evaluation/config.py
      - evaluation/errors.py
      - evaluation/metrics.py
      - evaluation/reporting
      - evaluation/seed_stats.py
      - evaluation/trial_row.py
      - infra/__init__.py
      - infra/atomic.py
      - infra/config_loading.py
      - infra/outputs.py
      - pipeline/__init__.py
      - pipeline/dataset/__init__.py
      - pipeline/dataset/config.py
      - pipeline/dataset/layout.py
      - pipeline/dataset/perception.py
      - pipeline/music/__init__.py
      - pipeline/music/pitch.py
      - pipeline/music/plan.py
      - pipeline/record/__init__.py
      - pipeline/record/mcap_io.py
      - pipeline/record/schemas.py
      - pipeline/sim
      - pipeline/teleop
      - training/__init__.py
      - training/config.py
      - training/data.py
      - training/policies/__init__.py
      - training/policies/contract.py
      - training/policies/segment_config.py
    params:
      - profile
      - evaluate.bootstrap
      - data_scaling
    outs:
      - evaluation/reports
    metrics:
      - evaluation/report_metrics.json:
          cache: false
    plots:
      - evaluation/report_plots/striking.csv:
          cache: false
          x: policy
          y: acc
          template: bar_horizontal
      - evaluation/report_plots/training_curves.csv:
          cache: false
          x: step
          y: train_loss
