# Faster R-CNN, camera only (the baseline of rcf): torchvision's RPN, RoIAlign and box head on radteach's
# CSPDarknet + FPN (strides 8/16/32/64), trained with torchvision's own losses (radteach.models.rcf).
# size: cpu (depth 0.33, width 0.125; two CPU cores), or YOLOX's nano, tiny, s, m, l, x; depth / width override it.
_target_: radteach.models.rcf.FasterRCNNDetector
num_classes: 1               # the simulator's classes: person
size: cpu
depth: null
width: null
backbone: cspdarknet         # or mobilenet_v3 (torchvision's MobileNetV3-Large FPN; size then sets the head widths)
weights: null                # a local torchvision state dict to start from, never downloaded (e.g. ImageNet's
                             # mobilenet_v3_large-8738ca79.pth for backbone mobilenet_v3); null: random init
radar: false
anchor_sizes: null           # per level (strides 8, 16, 32, 64) anchor sizes in px; null: [[16], [32], [64], [128]]
aspect_ratios: [1.0, 2.0, 3.0]   # anchor height / width: people are tall
rpn_pre_nms_top_n: [1000, 500]   # [training, testing] per level, before the RPN's NMS
rpn_post_nms_top_n: [500, 250]   # [training, testing] per image, after it
rpn_batch_size: 256          # anchors sampled per image for the RPN loss
box_batch_size: 128          # proposals sampled per image for the box head's loss
bn_momentum: 0.1             # the backbone's BatchNorm (YOLOX's 0.03 lags too far behind a detector trained from scratch)
