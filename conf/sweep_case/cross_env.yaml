# @package _global_
# env_sweep case: the cross-environment row. The radar student is trained on the camera's labels of the three
# scenes where the camera can label (indoor_normal, outdoor_near, outdoor_far: sessions.count of each) and
# tested in the fourth, the dark room, where the camera teacher is measured too.
defaults:
  - override /env: indoor_lowlight
sessions:
  train_env: [indoor_normal, outdoor_near, outdoor_far]
