# @package _global_
# Train radteach's default camera teacher (detector, pose, activity) on simulator renders.
# `python -m radteach train +exp=teacher_synth`; the weights land in <run>/weights/.
defaults:
  - /sim: default
  - /env: indoor_normal
  - override /data: null
  - _self_

job: radteach.tasks.teacher_synth.teacher_synth
teacher_synth:
  envs: [indoor_normal, outdoor_near, outdoor_far]   # normal light only: the teacher is not told about the dark
  first_seed: 1000           # training sessions use seeds first_seed ..; experiments use 0 .., evaluation 9000 ..
  train_sessions_per_env: 4
  val_sessions_per_env: 1
  kinematic_sessions_per_env: 20   # extra, renderless sessions (truth only) for the activity network
  kinematic_seed_offset: 100       # their seeds: first_seed + offset * (env index + 1) ..
  detector: {}               # radteach.camera.train_synthetic.DetectorTrainSettings
  pose: {}                   # radteach.camera.train_synthetic.PoseTrainSettings
  activity: {}               # radteach.camera.train_activity.ActivityTrainSettings
sim:
  duration_s: 20.0
cache_dir: ${oc.env:RADTEACH_CACHE,'~/.cache/radteach'}/sessions
workers: 2
