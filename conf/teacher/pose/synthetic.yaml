# radteach's small top-down heatmap pose network, trained on simulator renders (train +exp=teacher_synth).
_target_: radteach.camera.pose.SyntheticPose
weights: teacher_pose.pt
