# RadHAR point clouds: two separate roots, validation split by file (never by window).
_target_: radteach.data.datamodule.RadharDataModule
train_root: null             # <root>/<activity>/*.txt, e.g. /tmp/radhar/Train
test_root: null              # a separate folder, evaluated once after training
input: points                # points | voxels (the authors' 10 x 32 x 32 per frame, built per batch)
window: 60                   # frames per window (the authors' 2 s)
stride: 10
max_points: 32               # per frame, highest intensity first
val_fraction: 0.2
batch_size: 64
num_workers: 0
seed: ${seed}
limit_files: null            # files per activity and root (smoke runs)
cache_dir: null              # parsed-file cache; null: $RADTEACH_CACHE or ~/.cache/radteach
augment:                     # training windows only (validation / test never); 0 turns a part off
  time_shift: 0              # frames: each window's start moves by up to this, clipped to the recording
  rotate_deg: 0.0            # x, y rotated about the vertical through the radar by up to this (degrees)
  scale: 0.0                 # x, y, z scaled about the window centroid by 1 +- this
  jitter_m: 0.0              # Gaussian noise on x, y, z per point (m)
  point_drop: 0.0            # probability of dropping each point
