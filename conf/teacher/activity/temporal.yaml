# Keypoint sequences -> temporal network.
_target_: radteach.camera.activity.ActivityClassifier
weights: teacher_activity_temporal.pt
