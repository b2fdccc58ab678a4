# The seed paper's CNN on skeleton images over a short window of frames.
_target_: radteach.camera.activity.ActivityClassifier
weights: teacher_activity.pt
