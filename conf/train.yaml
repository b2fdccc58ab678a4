# `python -m radteach train +exp=NAME [key=value ...]`; `--multirun` sweeps, e.g. seed=0,1,2.
defaults:
  - student: pointnet_temporal
  - data: radhar
  - trainer: cpu
  - logger: tensorboard
  - callbacks: default
  - _self_

seed: 0
job: radteach.tasks.train.train_student   # the function that does the work (experiments may name another)
out: null                    # run folder; null: outputs/train/<date>/<time>
threads: null                # torch intra-op threads (null: torch's default)
optimizer:
  _target_: torch.optim.AdamW
  _partial_: true
  lr: 0.002
  weight_decay: 0.01
scheduler:
  _target_: torch.optim.lr_scheduler.OneCycleLR
  _partial_: true
  max_lr: ${optimizer.lr}
  total_steps: null          # filled in by the task: epochs x batches per epoch
  pct_start: 0.15
system:
  ema_decay: 0.995           # null: no weight averaging
  label_smoothing: 0.05
  gce_q: 0.0                 # 0: cross-entropy; (0, 1]: generalised cross-entropy, robust to wrong labels
  frame_loss: 0.0            # > 0: also train per-frame logits on every row's label (needs student.frame_head=true)
refit: 0                     # k > 0: after the validated fit, train k students (seeds seed, seed + 1, ...) again for the same
                             # epochs on the training and validation files together and test the mean of their
                             # probabilities (the validated fit gives the validation figures: validated/...)
baselines: []                # radteach.eval.baselines to run beside the student: hgb, svm, mlp, cnn_bilstm
baseline_options: {}         # keyword options per baseline, e.g. {cnn_bilstm: {epochs: 5}}

hydra:
  run:
    dir: ${default:${out},outputs/train/${now:%Y-%m-%d}/${now:%H-%M-%S}}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
