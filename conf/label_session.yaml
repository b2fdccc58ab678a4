# `python -m radteach label session=DIR out=DIR [label.assign=paper] [teacher/detector=hog ...]`:
# radar DSP + camera teacher + correlation labeler on one session -> a labeled radar folder.
defaults:
  - radar: default
  - teacher: default
  - label: default
  - _self_
session: ???                 # the session folder (real or simulated)
out: ???                     # the new output folder
radar:
  cluster:
    eps: 0.5                 # people: one cluster per body
  tracker:
    process_noise: 4.0
    measurement_noise: 0.25
    max_misses: 20
threads: null
