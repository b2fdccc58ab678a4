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
  # Rendered sessions for the detector and pose network. Normal light only: the teacher is not told
  # about the dark. The shipped weights are indoor's: with ~8 CPU-minutes a network, a mix with the
  # outdoor scenes (people 20-40 px tall) reached val AP50 0.44 / PCK 0.43 over the three scenes, indoor
  # alone 0.999 / 0.93 (experiments/teacher.md); retrain with envs=[outdoor_near, outdoor_far] for outdoors.
  envs: [indoor_normal]
  first_seed: 1000           # training sessions use seeds first_seed ..; experiments use 0 .., evaluation 9000 ..
  train_sessions_per_env: 23
  val_sessions_per_env: 1
  # Extra, renderless sessions (truth only) for the activity network, which needs far more people;
  # the activity network works from normalised keypoints and floor motion, so all scenes help it.
  kinematic_envs: [indoor_normal, outdoor_near, outdoor_far]
  kinematic_sessions_per_env: 20
  kinematic_seed_offset: 100       # their seeds: first_seed + offset * (env index + 1) ..
  detector: {}               # radteach.camera.train_synthetic.DetectorTrainSettings
  pose: {}                   # radteach.camera.train_synthetic.PoseTrainSettings
  activity: {}               # radteach.camera.train_activity.ActivityTrainSettings
sim:
  duration_s: 20.0
cache_dir: ${oc.env:RADTEACH_CACHE,'~/.cache/radteach'}/sessions
workers: 2
