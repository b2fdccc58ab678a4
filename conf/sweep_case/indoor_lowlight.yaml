# @package _global_
# env_sweep case: indoor_lowlight. A camera cannot label in the dark, so, as in the seed paper, the radar
# student learns from the camera's labels of the same room in daylight (indoor_normal sessions) and is
# tested on dark sessions, where the camera teacher is measured too.
defaults:
  - override /env: indoor_lowlight
sessions:
  train_env: indoor_normal
