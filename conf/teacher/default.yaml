# The camera teacher (radteach.camera.teacher.Teacher). Swap one part at a time, e.g.
# teacher/detector=hog, teacher/pose=keypointrcnn teacher.pose.weights=/path/keypointrcnn.pth
defaults:
  - detector: synthetic
  - pose: synthetic
  - activity: temporal
  - _self_
batch_size: 8                # frames per detector / pose batch
min_track_frames: 8          # shorter camera tracks are dropped (flicker, false alarms)
tracker: {}                  # radteach.camera.track.GroundTrackerSettings (defaults for a 15 fps camera)
stitch: {}                   # radteach.camera.stitch.StitchSettings (join broken-off tracks afterwards); null: off
