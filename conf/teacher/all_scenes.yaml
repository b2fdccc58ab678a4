# The same teacher with the weights trained on all three normal-light scenes (indoor_normal, outdoor_near,
# outdoor_far; `python -m radteach train +exp=teacher_synth_all`, ~15 min): works outdoors, where the
# default (indoor-only) weights find few people, at some cost indoors (experiments/teacher.md).
# `teacher=all_scenes`; env_sweep uses it in every environment.
defaults:
  - default
  - _self_
detector:
  weights: teacher_all_detector.pt
pose:
  weights: teacher_all_pose.pt
activity:
  weights: teacher_all_activity.pt
