# radteach's small CenterNet-style person detector, trained on simulator renders (train +exp=teacher_synth).
_target_: radteach.camera.detect.SyntheticDetector
weights: teacher_detector.pt   # a bare name is looked up in radteach/weights/
