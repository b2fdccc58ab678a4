# torchvision Faster R-CNN (COCO), weights from a local file you download once (see README).
_target_: radteach.camera.detect.FasterRcnnDetector
weights: ???                   # e.g. ~/models/fasterrcnn_resnet50_fpn_coco-258fb6c6.pth
backbone: resnet50_fpn         # or mobilenet_v3
