# Keypoint sequences (2 s windows centred on each frame) + floor motion -> temporal CNN (the default).
_target_: radteach.camera.activity.ActivityClassifier
weights: teacher_activity.pt
batch_size: 256
