# @package _global_
# env_sweep case: indoor_normal, the radar student trained on the camera's labels of indoor_normal sessions.
defaults:
  - override /env: indoor_normal
