# `python -m radteach evaluate-teacher env=<env> [teacher/detector=hog ...]`: the camera teacher on
# simulated sessions it never saw, against their ground truth.
defaults:
  - sim: default
  - env: indoor_normal
  - teacher: default
  - _self_
seeds: [9000, 9001, 9002, 9003, 9004, 9005, 9006, 9007, 9008, 9009]  # evaluation sessions (teacher_synth trains from 1000)
sim:
  duration_s: 20.0
  radar:
    capture: false           # camera-only sessions: the teacher reads no radar (2.8 MB instead of 0.3 GB each)
cache_dir: ${oc.env:RADTEACH_CACHE,'~/.cache/radteach'}/sessions
workers: 2                   # processes simulating missing sessions
max_frames: null             # per session (null: all); smoke tests use a few
examples: 4                  # frames drawn with boxes and skeletons
threads: null                # torch intra-op threads (null: torch's default)
out: null                    # run folder; null: outputs/evaluate-teacher/<date>/<time>
hydra:
  run:
    dir: ${default:${out},outputs/evaluate-teacher/${now:%Y-%m-%d}/${now:%H-%M-%S}}
  sweep:
    dir: multirun/evaluate-teacher/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
