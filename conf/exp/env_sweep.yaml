# @package _global_
# The seed paper's Figure 8 / Table 4: har_indoor in every environment, 3 seeds each, one command:
# `python -m radteach train +exp=env_sweep`. Each seed re-splits the sessions and re-initialises the
# students. At the end radteach.eval.sweep_table.SweepTable writes paper_tables.md and figure8.png
# into the sweep folder (multirun/train/<date>/<time>/).
defaults:
  - har_indoor
  - /sweep_case: indoor_normal   # swept below: the environment (+ where the training labels come from)
  - override /teacher: all_scenes   # one teacher for every scene: the default weights know only indoor_normal
  - _self_

sessions:
  count: 20                  # per environment, the same 20 for each seed (split 12 / 4 / 4): 9 GB of cached sessions
                             # each; 10 gave 2 test sessions a seed and a spread of +-3 points (paper_tables.md)

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      sweep_case: indoor_normal,indoor_lowlight,outdoor_near,outdoor_far,cross_env   # conf/sweep_case/
      seed: 0,1,2
  callbacks:
    sweep_table:
      _target_: radteach.eval.sweep_table.SweepTable
