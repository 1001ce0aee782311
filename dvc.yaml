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
        - pipeline/params.py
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
      policy: ${train_matrix.policies}
      seed: ${train_matrix.seeds}
    cmd: copolicy train --params params.yaml --policy ${item.policy} --seed ${item.seed} --dataset datasets/chime --out runs/train/${item.policy}/${item.seed} --no-progress
    deps:
      - datasets/chime
      - training
    params:
      - profile
      - profiles
      - train
    outs:
      - runs/train/${item.policy}/${item.seed}
