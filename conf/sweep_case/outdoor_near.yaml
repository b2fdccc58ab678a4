# @package _global_
# env_sweep case: outdoor_near, the radar student trained on the camera's labels of outdoor_near sessions.
defaults:
  - override /env: outdoor_near
