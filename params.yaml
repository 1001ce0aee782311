# copolicy parameters (units in the key names: _m metres, _deg degrees, _s seconds, _hz hertz).
# Profiles select sizes only; every profile runs the same code path.
# Pick one: edit `profile:` below, run `dvc exp run -S profile=smoke`, or pass
# `--profile smoke` to a single `copolicy` command.
profile: default

profiles:
  smoke:            # CI, a few minutes
    collect: {episodes: 8}
    perception: {scenes: 8}
    anchors: {count: 24}       # 3 a style: the bank only has to exist and answer (reading the corpus is most of its time)
    train: {steps: 2, batch_size: 4, val_every: 2, checkpoint_every: 2, val_batches: 1, perception_batch: 2}
    evaluate: {max_trials_per_group: 2, workers: 1, latency_calls: 5, bootstrap: 200}
    cocreate: {max_sessions_per_kind: 1, bootstrap: 200}
    ladder: {trials: 2, consistency_scenes: 2}
    perception_probe: {fit_scenes: 20}
  default:          # a 2-core laptop, ~2 h 35 min (issue #11 asks <= 2 h): 1,000 demonstrations; 1,000 steps a run (E-034: 300 steps gave GMP 0.18)
    collect: {episodes: 1000}
    anchors: {count: 240}
    train: {steps: 1000}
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
  arms:
    recoil:                               # the arm controller's strike reflex (pipeline/sim/recoil.py; E-032):
      enabled: true                       # a touch of the moving mallet head clamps the command behind the touch pose
      trigger_n: 0.2                      # touch-sensor force that triggers it, N
      back_off_s: 0.04                    # the clamp stands this much of the arm's own motion behind the touch
      min_speed_rad_s: 0.05               # a resting mallet (a swinging tube runs into it) does not recoil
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
  layouts:                                # rack layout per scene (pipeline/sim/layouts.py; E-050): the policy must find the tube
    enabled: false                        # false: every scene has world.rack above
    tube_counts: [4, 6, 7, 8]             # 5 is never drawn: the generalisation suite's pentatonic rack is a held-out count
    pitch_pool: [C4, D4, E4, F4, G4, A4, B4, C5]   # a layout is a contiguous run of these (so never the gapped pentatonic set)
    spacing_m: [0.055, 0.075]             # tube axis to tube axis, uniform; the suite's wide rack (8.5 cm) lies beyond it

teleop:
  horizon_steps: 32                       # H: ticks per demonstration segment (1.6 s at 20 Hz)
  modes: [front, swing_left, swing_right, high, low, tap]
  overshoot_m: 0.025                      # drive planned past the contact point; the reflex makes it forgiving (E-032)

build:
  repo_id: copolicy/chime
  split_fractions: {train: 0.8, val: 0.1, test: 0.1}   # by scene
  split_seed: 0
  vcodec: libsvtav1                                    # AV1 decodes ~15x faster than h264

perception:                 # copolicy perception: pre-action frames of scenes without demonstrations, for the
  scenes: 12000             # training-only perception losses (train.perception_batch); 0 = none. 12,000: E-023
  seed: 0                   # scene i depends only on (seed, i), on a stream no collection or suite draws from

anchors:
  seed: 0
  max_tunes_read: 3000      # corpus tunes parsed at most
  max_latency_ms: 500.0     # written into each anchor's expected plan
  tempo_limit_bpm: 133.0    # single-arm repetition limit (playability tags use two arms)
  tempo_weight: 0.15        # retrieval score = cosine + tempo term + metre term
  meter_weight: 0.1

train:
  batch_size: 16
  threads: 1                # torch.set_num_threads; 1: `make repro` (copolicy/repro.py) runs two 1-core training stages side by side on 2 cores (E-051, E-054)
  precision: auto           # bf16 autocast (fp32 weights/heads/losses) where the device has native bf16 (AMX/AVX512-BF16, CUDA), else fp32: emulated bf16 is ~10x slower (E-042, E-044)
  warmup_steps: 30          # linear warm-up, then cosine decay to 5 % of the peak lr
  ema_decay: 0.0            # 0 = off, e.g. 0.995
  val_every: 100            # steps between validation losses (val split)
  checkpoint_every: 100
  val_batches: 4
  image_shift_px: 4         # random-shift augmentation of training frames, pixels (training.augment); E-020, E-022, E-023
  image_brightness: [1.0, 1.0]   # (low, high) gain on each training frame's colours (training.augment); off until selected (issue #36)
  perception_batch: 16      # perception-set frames per step for the auxiliary read-outs (0 = off); E-023
  ray_address: null         # e.g. auto or ray://head:10001: each training run is a Ray task there (docs/speed.md, "Scale-out")
  overrides: {}             # policy config fields, e.g. {mode: chunk}

train_matrix:               # which policies train with which seeds (fixed lists: DVC reads them before profiles apply)
  replicated:               # DVC stage train@<policy>-<seed>: the headline comparison, every seed (docs/setup.md, "Profiles")
    policies: [gmp, bc_resnet]   # GMP and the best baseline on the validation suite (BC-ResNet, E-038)
    seeds: [0, 1, 2]
  single:                   # DVC stage train_single@<policy>-<seed>: ablations, the other baselines, the ladder's reference
    policies: [diffusion, act, bc_tokens, gp2e, gmp_no_swin, gmp_no_densenet, gmp_no_gsa, gmp_mse]
    seeds: [0]              # the powered matrix (`study`, docs/setup.md) adds seeds, gmp_privileged and diffusion_joints (E-052)

evaluate:                   # closed-loop striking evaluation (copolicy evaluate)
  workers: 2                # trial processes
  threads: 1                # torch threads per process, and for the Freq (latency) pass
  latency_calls: 50         # timed policy calls (after 5 warm-up calls) for Freq
  max_trials_per_group: null
  bootstrap: 2000           # resamples for the 95% CIs
  save_audio: true
  ray_address: null         # e.g. auto or ray://head:10001: trials run as Ray tasks there (docs/speed.md, "Scale-out"); null = local workers
  ray_chunk: 10             # trials per Ray task
  rollout:
    tail_ticks: 8           # ticks after the segment, holding its last command
    approach_m: 0.06        # E_vis / E_sem threshold (closest approach of the planned mallet to the rack)
    listen_after_s: 0.1     # F_s = first note heard after this

scenario_suites: [default, ablation, generalisation]   # DVC stage scenarios@<suite> (evaluation/suites/<suite>.yaml)

evaluation_rows:            # DVC stage evaluate@<row>: a policy on suites, every seed its checkpoints trained with (train_matrix)
  gmp:              {policy: gmp, checkpoints: runs/train/gmp, suites: [default, ablation, generalisation]}
  diffusion:        {policy: diffusion, checkpoints: runs/train/diffusion, suites: [default, generalisation]}
  diffusion_ddim10: {policy: diffusion_ddim10, checkpoints: runs/train/diffusion, suites: [default, generalisation]}
  act:              {policy: act, checkpoints: runs/train/act, suites: [default, generalisation]}
  bc_resnet:        {policy: bc_resnet, checkpoints: runs/train/bc_resnet, suites: [default, generalisation]}
  bc_tokens:        {policy: bc_tokens, checkpoints: runs/train/bc_tokens, suites: [default, generalisation]}
  gp2e:             {policy: gp2e, checkpoints: runs/train/gp2e, suites: [default, generalisation]}
  gmp_no_swin:      {policy: gmp_no_swin, checkpoints: runs/train/gmp_no_swin, suites: [ablation]}
  gmp_no_densenet:  {policy: gmp_no_densenet, checkpoints: runs/train/gmp_no_densenet, suites: [ablation]}
  gmp_no_gsa:       {policy: gmp_no_gsa, checkpoints: runs/train/gmp_no_gsa, suites: [ablation]}
  gmp_mse:          {policy: gmp_mse, checkpoints: runs/train/gmp_mse, suites: [ablation]}

perception_probe:           # copolicy diagnose perception (evaluation/perception_probe.py; E-050): did a policy see the target tube?
  fit_scenes: 400           # probe-fit frames of training-family layouts, on a stream of their own (never a suite's scenes)
  seed: 0
  ridge_alphas: [0.01, 0.1, 1.0, 10.0, 100.0]   # chosen per tube slot by 5-fold cross-validation on the fit frames
  folds: 5
  checkpoints:              # DVC stage diagnose_perception@<name> on the generalisation suite; the report's perception table
    gmp: runs/train/gmp/0
    bc_resnet: runs/train/bc_resnet/0

data_scaling:               # DVC stages train_scaling@<policy>-<percent>, evaluate_scaling@<policy>-<percent>: the report's data-scaling curve
  policies: [gmp, bc_resnet]   # GMP and the best baseline on the validation suite (E-038)
  train_percent: [25]          # the first 25 % of the train split's demonstrations (study: [25, 50], E-052); 100 % is the train_matrix run of `seed`
  seed: 0
  suite: default

ladder:                     # copolicy diagnose ladder (DVC stage ladder): how precise a policy must be
  suite: validation         # selection data, never an evaluation suite
  trials: null              # all 60
  rack_errors_m: [0.003, 0.006, 0.01, 0.02]
  joint_offsets_rad: [0.005, 0.01, 0.02]
  blind: true
  camera_blind: true        # expert planning for the rack as the nominal camera would see it (the camera jitter ignored)
  consistency_scenes: 30
  near_shift_m: 0.001
  seed: 0
  policies:                 # rung name -> checkpoint (seed 0)
    gmp: runs/train/gmp/0
    bc_resnet: runs/train/bc_resnet/0

cocreate:                   # co-creation study (copolicy cocreate); DVC stage cocreate
  sessions: default         # cocreation/session_sets/default.yaml
  policies: [gmp, diffusion, bc_resnet, bc_tokens, gp2e, expert]   # dvc.yaml lists their checkpoints as deps
  planners: [anchored, unanchored]
  checkpoints_dir: runs/train
  checkpoint_seed: 0        # the policy checkpoints performing (runs/train/<policy>/<seed>)
  raters: 10                # computational listeners (a proxy for the paper's 10 expert players)
  human_raters: []          # ids that get blinded assignments for `copolicy ratings import`
  panel_seed: 0
  workers: 2
  max_sessions_per_kind: null
  bootstrap: 2000
  controls: [planned_clean, off_beat, wrong_key, flail, monotone, echo, silence]   # validity controls (cocreation/controls.py), rated blind with the policies
  validity_sessions: [heldout]   # their controls too (a calibration study rated by the same panel): the checks pool 16 sessions (docs/study.md, "Listener validity")
