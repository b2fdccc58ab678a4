# @package _global_
# The main job: the camera teaches the radar, indoors in normal light (the seed paper's set-up).
# `python -m radteach train +exp=har_indoor [env=outdoor_far] [seed=3] [sessions.count=20]`
# Simulates sessions (cached), runs the radar DSP and the camera teacher on each, labels the radar
# tracks by correlation, trains the student on the camera's labels and, beside it, on ground truth,
# and tests both on held-out sessions against ground truth. Splits are by session, 60/20/20.
defaults:
  - /sim: default
  - /env: indoor_normal
  - /radar: default
  - /teacher: default
  - /label: default
  - override /student: point_tcn_track   # val 0.890 vs point_tcn 0.874, micro_doppler_cnn 0.833 (experiments/paper_tables.md)
  - override /data: null
  - _self_

job: radteach.tasks.har_indoor.har_indoor
sessions:
  count: 40                  # simulated sessions (30 s, ~0.45 GB each); split 60/20/20 into train/val/test by session
                             # (radar on the same 8 test sessions: 0.802 / 0.861 / 0.876 / 0.890 from 6 / 12 / 18 / 24)
  first_seed: 0              # session k uses sim.seed = first_seed + k
  split: [0.6, 0.2, 0.2]
  train_env: null            # train/val sessions from this env instead (e.g. indoor_normal when env is dark)
sim:
  duration_s: 30.0
  num_people: [1, 3]
teacher:
  tracker:
    process_noise: 4.0       # people start and stop running: the camera tracker's default (1.0, a walker) broke
                             # runners' tracks, so the labeler found too few (experiments/paper_tables.md)
radar:
  cluster:
    eps: 0.5                 # people: one cluster per body
  tracker:
    process_noise: 4.0       # people turn, stop, fall: more manoeuvre than the DSP default
    measurement_noise: 0.25
    max_misses: 20           # 1 s at 20 Hz: keep a person's track through short dropouts
windows:
  window: 20                 # radar frames per sample (1 s at 20 Hz); its centre row's label is the sample's
  stride: 5
  context: 5                 # the student also sees 5 frames before and after (T = 30); the samples stay the same
                             # (validation 0.877 / 0.878 for 2 seeds vs 0.862-0.873 for 3 seeds without; paper_tables.md)
  max_points: 32
  batch_size: 64
system:
  use_weights: true          # weight each sample's loss by the teacher's confidence (val 0.739 vs 0.720 without)
  target: hard               # hard (teacher's arg-max) or soft (its probabilities)
  frame_loss: 0.5            # the student also learns every frame's label, so it can tell where in a window the
                             # activity changes (validation +0.002 camera-trained, +0.009 ground-truth-trained,
                             # means of 3 draws; paper_tables.md, session 12)
learning_curve: null         # e.g. [1, 3, 6, 10]: also train on only the first k training sessions
cache_dir: ${oc.env:RADTEACH_CACHE,'~/.cache/radteach'}
workers: 2                   # processes for simulation and per-session DSP + teacher + labeler
threads_per_worker: 1
trainer:
  max_epochs: 15
