# The seed paper's CNN on skeleton images (the pose drawn as an image) over a window of frames.
_target_: radteach.camera.activity.ActivityClassifier
weights: teacher_activity_skeleton.pt
batch_size: 256
