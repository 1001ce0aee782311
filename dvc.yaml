stages:
  collect:
    foreach: ${collect.shards}
    do:
      cmd: copolicy collect --params params.yaml --shard ${item} --out datasets/raw/shard-${item}
      deps:
        - pipeline/sim
        - pipeline/teleop
        - pipeline/record
        - pipeline/music
        - copolicy/params.py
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
      - pipeline/dataset
      - pipeline/record/mcap_io.py
    params:
      - build
    outs:
      - datasets/chime

  perception:
    cmd: copolicy perception --params params.yaml --out datasets/perception --no-progress
    deps:
      - pipeline/sim
      - pipeline/dataset/perception.py
      - pipeline/record/mcap_io.py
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
      - pipeline/anchors
      - pipeline/music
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
    cmd: copolicy train --params params.yaml --policy ${item.policy} --seed ${item.seed} --dataset datasets/chime --perception datasets/perception --out runs/train/${item.policy}/${item.seed} --no-progress
    deps:
      - datasets/chime
      - datasets/perception
      - training
    params:
      - profile
      - profiles
      - train
    outs:
      - runs/train/${item.policy}/${item.seed}

  train_single:
    matrix:
      policy: ${train_matrix.single.policies}
      seed: ${train_matrix.single.seeds}
    cmd: copolicy train --params params.yaml --policy ${item.policy} --seed ${item.seed} --dataset datasets/chime --perception datasets/perception --out runs/train/${item.policy}/${item.seed} --no-progress
    deps:
      - datasets/chime
      - datasets/perception
      - training
    params:
      - profile
      - profiles
      - train
    outs:
      - runs/train/${item.policy}/${item.seed}

  train_scaling:
    matrix:
      policy: ${data_scaling.policies}
      percent: ${data_scaling.train_percent}
    cmd: copolicy train --params params.yaml --policy ${item.policy} --seed ${data_scaling.seed} --train-percent ${item.percent} --dataset datasets/chime --perception datasets/perception --out runs/scaling/${item.policy}-${item.percent} --no-progress
    deps:
      - datasets/chime
      - datasets/perception
      - training
    params:
      - profile
      - profiles
      - train
    outs:
      - runs/scaling/${item.policy}-${item.percent}

  scenarios:
    foreach: ${scenario_suites}
    do:
      cmd: copolicy scenarios --params params.yaml --suite ${item} --out runs/scenarios/${item}.json
      deps:
        - evaluation/scenarios.py
        - evaluation/suites
        - pipeline/sim
        - pipeline/teleop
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
        - evaluation/config.py
        - evaluation/controllers.py
        - evaluation/rollout.py
        - evaluation/errors.py
        - evaluation/strike_mode.py
        - evaluation/metrics.py
        - evaluation/evaluate.py
        - copolicy/commands/evaluate.py
        - pipeline/sim
        - pipeline/music
        - training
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
      - evaluation/config.py
      - evaluation/controllers.py
      - evaluation/rollout.py
      - evaluation/errors.py
      - evaluation/strike_mode.py
      - evaluation/metrics.py
      - evaluation/evaluate.py
      - copolicy/commands/evaluate.py
      - pipeline/sim
      - pipeline/music
      - training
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
      - evaluation/config.py
      - evaluation/controllers.py
      - evaluation/rollout.py
      - evaluation/errors.py
      - evaluation/strike_mode.py
      - evaluation/metrics.py
      - evaluation/evaluate.py
      - copolicy/commands/evaluate.py
      - pipeline/sim
      - pipeline/teleop
      - pipeline/music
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
      - evaluation/cocreate
      - evaluation/sessions
      - evaluation/rollout.py
      - evaluation/controllers.py
      - evaluation/evaluate.py
      - evaluation/config.py
      - pipeline/planner
      - pipeline/ratings
      - pipeline/sim
      - pipeline/music
      - training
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
      - runs/train/gmp_privileged/0
      - runs/train/bc_resnet/0
      - evaluation/ladder.py
      - copolicy/commands/ladder.py
      - copolicy/commands/diagnose.py
      - evaluation/perturbed_expert.py
      - evaluation/suites
      - evaluation/scenarios.py
      - evaluation/controllers.py
      - evaluation/rollout.py
      - evaluation/evaluate.py
      - pipeline/sim
      - pipeline/teleop
      - training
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
        - evaluation/perception_probe.py
        - copolicy/commands/perception_probe.py
        - evaluation/controllers.py
        - pipeline/sim
      params:
        - profile
        - profiles
        - perception_probe
        - world
      outs:
        - runs/diagnose/perception/${key}

  report:
    cmd: copolicy report --params params.yaml --eval runs/eval --cocreate runs/cocreate --train runs/train --ladder runs/ladder --perception runs/diagnose/perception --scaling runs/eval_scaling --dataset datasets/chime --out evaluation/reports --metrics evaluation/report_metrics.json --plots evaluation/report_plots
    deps:
      - runs/eval
      - runs/eval_scaling
      - datasets/chime/meta/splits.json
      - runs/cocreate
      - runs/train
      - runs/ladder
      - runs/diagnose/perception
      - evaluation/reporting
      - evaluation/metrics.py
      - evaluation/seed_stats.py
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
