# @package _global_
# The teacher for all normal-light scenes: teacher_synth on 12 rendered sessions (+1 validation) of each of
# indoor_normal, outdoor_near and outdoor_far. `python -m radteach train +exp=teacher_synth_all`; copy
# <run>/weights/teacher_{detector,pose,activity}.pt to radteach/weights/teacher_all_{...}.pt to ship them
# (they are the weights of `teacher=all_scenes`).
defaults:
  - teacher_synth
  - _self_

teacher_synth:
  envs: [indoor_normal, outdoor_near, outdoor_far]
  train_sessions_per_env: 12
  pose:                      # the shipped teacher_all weights' settings (teacher_synth's have moved on)
    width: 24
    decoder_width: 48
    bent_arm_boost: 0.0
    epochs: 18
    num_threads: 1
