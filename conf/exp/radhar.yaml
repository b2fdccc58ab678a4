# @package _global_
# RadHAR: real IWR1443 point clouds of 5 activities; radteach's point student against the published
# baselines. `python -m radteach train +exp=radhar data.train_root=PATH data.test_root=PATH`
# The recipe below is point_tcn's (experiments/radhar.md); the earlier point students were run with
# train.yaml's optimiser and 25 epochs.
defaults:
  - override /student: point_tcn
  - override /data: radhar
baselines: [hgb, svm, mlp, cnn_bilstm]
refit: 2                     # test two students trained again on all training files (validation files too), same 12
                             # epochs, their probabilities averaged. One such student, held out: 0.984 / 0.985 / 0.983 /
                             # 0.986 / 0.978 (seeds 0-4) vs 0.966 / 0.982 / 0.974 for the validated fit's best epoch
                             # (seeds 0-2); two: 0.985 on the mean of the ten pairs (experiments/radhar.md, session 13)
ensemble: hgb                # also the student averaged with HGB (weight chosen on validation, by the validated fit):
                             # ensemble/test_acc
optimizer:
  lr: 0.003
  weight_decay: 0.05
system:
  label_smoothing: 0.1
trainer:
  max_epochs: 12
data:
  augment:
    time_shift: 5            # training windows start up to +-5 frames off the stride-10 grid: validation
                             # 0.9844 / 0.9853 vs 0.9809 / 0.9853 without (seeds 0 / 1); rotation, scale,
                             # jitter and point dropout did not help on validation (experiments/radhar.md, session 6)
