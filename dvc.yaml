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
