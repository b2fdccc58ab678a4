# @package _global_
# env_sweep case: outdoor_far, the radar student trained on the camera's labels of outdoor_far sessions.
defaults:
  - override /env: outdoor_far
