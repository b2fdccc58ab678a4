# torchvision Keypoint R-CNN (COCO-17), weights from a local file you download once (see README).
_target_: radteach.camera.pose.KeypointRcnnPose
weights: ???                   # e.g. ~/models/keypointrcnn_resnet50_fpn_coco-fc266e95.pth
