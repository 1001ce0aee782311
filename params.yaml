# copolicy parameters (units in the key names: _m metres, _deg degrees, _s seconds, _hz hertz).
# Profiles select sizes only; every profile runs the same code path.
# Pick one: edit `profile:` below, run `dvc exp run -S profile=smoke`, or pass
# `--profile smoke` to a single `copolicy` command.
profile: default

profiles:
  smoke:            # CI, a few minutes
    collect: {episodes: 8}
    anchors: {count: 160}
    train: {steps: 2, batch_size: 4, val_every: 2, checkpoint_every: 2, val_batches: 1}
  default:          # a 2-core laptop
    collect: {episodes: 240}
    anchors: {count: 240}
    train: {steps: 300}
  paper:            # the paper's 350 demonstrations; train on a GPU (--device cuda)
    collect: {episodes: 350}
    anchors: {count: 400}
    train: {steps: 20000, batch_size: 64, val_every: 1000, checkpoint_every: 1000}

collect:
  seed: 0           # episode i depends only on (seed, i)
  workers: 2        # processes per shard
  shards: [0, 1]    # DVC stages collect@0, collect@1; each takes a contiguous block of episodes

world:
  rack:
    notes: [C4, D4, E4, F4, G4, A4, B4]   # the pentatonic rack: [C4, D4, E4, G4, A4]
    spacing_m: 0.065
    position_m: [0.43, 0.0, 1.0]          # crossbar centre
    joint_damping: 0.015                  # N·m·s/rad, ball joints
  camera:
    width: 128
    height: 128
  physics:
    timestep_s: 0.002
    control_hz: 20.0
    audio_rate_hz: 22050
  randomization:
    rack_xy_m: 0.025
    rack_z_m: 0.02
    rack_yaw_deg: 8.0
    p_occluded: 0.12
    max_occluded: 2
    p_vibrating: 0.2
    vibration_deg: [0.4, 1.5]
  contacts:
    audible_impulse_ns: [0.004, 0.25]     # N·s band of a clean, audible strike

teleop:
  horizon_steps: 32                       # H: ticks per demonstration segment (1.6 s at 20 Hz)
  modes: [front, swing_left, swing_right, high, low, tap]

build:
  repo_id: copolicy/chime
  split_fractions: {train: 0.8, val: 0.1, test: 0.1}   # by scene
  split_seed: 0
  vcodec: libsvtav1                                    # AV1 decodes ~15x faster than h264

anchors:
  seed: 0
  max_tunes_read: 3000      # corpus tunes parsed at most
  max_latency_ms: 500.0     # written into each anchor's expected plan
  tempo_limit_bpm: 133.0    # single-arm repetition limit (playability tags use two arms)
  tempo_weight: 0.15        # retrieval score = cosine + tempo term + metre term
  meter_weight: 0.1

train:
  batch_size: 16
  threads: 2                # torch.set_num_threads
  warmup_steps: 30          # linear warm-up, then cosine decay to 5 % of the peak lr
  ema_decay: 0.0            # 0 = off, e.g. 0.995
  val_every: 100            # steps between validation losses (val split)
  checkpoint_every: 100
  val_batches: 4
  overrides: {}             # policy config fields, e.g. {mode: chunk}

train_matrix:               # DVC stage train@<policy>-<seed>
  policies: [gmp, gmp_no_swin, gmp_no_densenet, gmp_no_gsa, gmp_mse, bc_resnet, bc_tokens]
  seeds: [0, 1, 2]
