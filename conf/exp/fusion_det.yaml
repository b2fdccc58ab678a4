# @package _global_
# Camera-only YOLOX against RV-YOLOX (camera + radar pseudo-image) on simulated sessions in the four environments.
# `python -m radteach train +exp=fusion_det [fusion_det.size=s trainer=gpu] [fusion_det.sessions.train=24]`
# `... "fusion_det.students=[faster_rcnn,rcf]"`: camera-only Faster R-CNN against the RCF-style detector (radar
# cluster boxes as extra proposals, a radar feature fused per proposal), trained and tested on the same frames.
# Trains both students identically on the mix of environments (ground-truth person boxes), tests each once on
# held-out sessions (other seeds), and writes COCO AP / AP50 / AP75 / APs / APm / APl / AR1 / AR10 / AR100
# overall and per environment, and rv_yolox − yolox, into metrics.json.
defaults:
  - /sim: default
  - /radar: default
  - /teacher: all_scenes     # used only with fusion_det.labels=teacher (it knows every normal-light scene)
  - override /student: rv_yolox
  - override /data: null
  - _self_

job: radteach.tasks.fusion_det.fusion_det
fusion_det:
  envs: [indoor_normal, indoor_lowlight, outdoor_near, outdoor_far]
  train_envs: null           # the training and validation sessions' environments; null: envs (the test ones)
  labels: truth              # the training and validation boxes: truth (the simulator's) | teacher (the camera
                             # teacher's confirmed tracks: the teacher-student variant; test boxes are always true)
  students: [yolox, rv_yolox]  # conf/student files; trained identically, the deltas are second − first
                             # (also faster_rcnn, rcf: torchvision's Faster R-CNN losses instead of SimOTA;
                             # rv_yolox_ms: the paper's multi-scale fusion block, level with rv_yolox: session 18)
  size: cpu                  # student.size for both: cpu (2 CPU cores), nano, tiny, s, m, l, x (YOLOX's)
  depth: null                # override the size's multipliers
  width: null
  sessions:                  # per environment; seeds first_seed .. in the order train, val, test
    first_seed: 0
    train: 12                # a seed fixes the scene's people for all four environments: 12 training scenes of 10 s
                             # (1-3 people each), 2 validation and 4 test scenes, the frames and disk of 6 / 1 / 2
                             # scenes of 20 s, so one scene decides less (experiments/fusion_tables.md, runs 11, 14)
    val: 2
    test: 4
    empty: 0                 # extra training scenes per environment with nobody in them (sim.num_people 0; seeds
                             # after the test ones): without, a dark training frame nearly always holds a person and
                             # rv_yolox fires in a dark room with nobody in view (fusion_tables.md, sessions 15-17)
  folders: null              # real data instead of simulation: {train: [DIR, ...], val: [...], test: [...]},
                             # each DIR a fusion folder (data_schema/fusion_folder.md); envs and sessions are unused
  frame_stride: 4            # every 4th camera frame (3.75 Hz): neighbouring frames are nearly the same image
  batch_size: 8
  camera_dropout: 0.0        # share of training frames with a black camera image (RCF paper: camera-disabled frames)
  radar_dropout: 0.0         # share of training frames with no radar
  person_radar_dropout: 0.0  # share of training person boxes whose radar points are removed (a person the radar
                             # misses: still, faded into the static map; experiments/fusion_tables.md, run 13)
  num_workers: 0
  radar_image:               # radteach.data.radar_image.RadarImageSettings
    radius_px: 4
    depth_m: [0.0, 15.0]
    velocity_mps: [-5.0, 5.0]
    snr_db: [0.0, 40.0]
    max_dt_s: 0.05           # one radar frame period at 20 Hz
  radar_proposals:           # radteach.data.radar_proposals: each radar cluster (DBSCAN with radar.cluster) as an image
                             # box, the rcf student's extra proposals (clusters behind the camera or outside the
                             # image are dropped and counted: data/<split>/clusters_behind, clusters_outside)
    margin_m: 0.05           # added to every side of the cluster's 3D box (m)
    min_extent_m: [0.4, 0.3, 1.4]  # smallest 3D box [x, y, z] (m) about the cluster's centre (few points of a person);
                             # with these, 83-85 % of person boxes have a radar box of IoU >= 0.5 (a 6 s session
                             # of seed 77, indoor_normal and outdoor_far: no seed of the experiment's splits)
  figure:                    # radteach.eval.detection_figure: test frames with each student's boxes (null: none)
    name: detections.png     # in the run folder
    group: null              # the result group shown; null: the darkest (lowest mean pixel value)
    frames: 4
    min_score: 0.3           # boxes drawn from this score up
  system:                    # radteach.systems.fusion_detection.FusionDetectionSystem
    score_thresh: 0.01         # the detections of every student (yolox's decoding, Faster R-CNN's box head)
    nms_iou: 0.65
    max_det: 100
    loss: {}                 # radteach.systems.yolox_loss.YoloxLossSettings (the YOLOX family only)
sim:
  duration_s: 10.0           # short scenes: more of them for the same frames (fusion_det.sessions)
radar:
  clutter_removal: false     # keep zero-Doppler returns: a person standing or lying still is one (with removal only
                             # ~40 % of person boxes have a radar point; without, all: experiments/fusion_tables.md)
  clutter_map_s: 5.0         # but subtract the running map of static returns: walls vanish, people stay (88 % of the
                             # points on a person, against 37 %; validation AP50 of rv_yolox 0.860 vs 0.707: run 7)
optimizer:
  lr: 0.003
  weight_decay: 0.0005
callbacks:
  checkpoint:
    monitor: val/AP          # the epoch of best validation AP (0.5:0.95): AP50 picked epochs of loose boxes
                             # (experiments/fusion_tables.md, sessions 15-16)
    mode: max
  early_stopping: null
trainer:
  max_epochs: 8              # about 11 (yolox) and 17 (rv_yolox) minutes on one busy CPU core at size cpu
  gradient_clip_val: 10.0
cache_dir: ${oc.env:RADTEACH_CACHE,'~/.cache/radteach'}
workers: 2                   # processes for simulation and the radar front end
threads: 1                   # torch threads: on a shared 2-core machine one thread is several times faster than two
