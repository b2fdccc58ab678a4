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
  # about the dark. The shipped default weights are indoor's; `+exp=teacher_synth_all` trains the same on
  # indoor_normal, outdoor_near and outdoor_far (teacher=all_scenes, experiments/teacher.md).
  envs: [indoor_normal]
  first_seed: 1000           # training sessions use seeds first_seed ..; experiments use 0 .., evaluation 9000 ..
  train_sessions_per_env: 46 # seeds 1000-1045 (+ validation 1046); 23 gave AP50 0.922 / PCK 0.812 / activity 0.895
  val_sessions_per_env: 1
  # Extra, renderless sessions (truth only) for the activity network, which needs far more people;
  # the activity network works from normalised keypoints and floor motion, so all scenes help it.
  kinematic_envs: [indoor_normal, outdoor_near, outdoor_far]
  kinematic_sessions_per_env: 20
  kinematic_seed_offset: 100       # their seeds: first_seed + offset * (env index + 1) ..
  # Further rendered sessions per env that the finished detector and pose network run on: their tracks, each
  # frame labelled from the person its box matches, teach the activity network the errors it meets at inference.
  track_sessions_per_env: 12
  track_seed_offset: 500           # their seeds: first_seed + offset + 100 * env index ..
  detector_weights: null     # a detector weights file to use instead of training one (e.g. teacher_detector.pt)
  pose_weights: null         # the same for the pose network; with both given only the activity network trains
  detector: {}               # radteach.camera.train_synthetic.DetectorTrainSettings
  pose:                      # radteach.camera.train_synthetic.PoseTrainSettings (experiments/teacher.md)
    width: 32                # 24 before
    decoder_width: 64        # 48 before
    bent_arm_boost: 3.0      # runners' bent arms drawn 4x as often: activity 0.906 -> 0.922 (30 epochs)
    epochs: 40               # 30: PCK 0.851, 40: 0.860 on the evaluation seeds
    num_threads: 2
  activity: {}               # radteach.camera.train_activity.ActivityTrainSettings
sim:
  duration_s: 20.0
  radar:
    capture: false           # the teacher reads only the camera: no 301 MB DCA1000 capture per session
cache_dir: ${oc.env:RADTEACH_CACHE,'~/.cache/radteach'}/sessions
workers: 2
