# RV-YOLOX with the paper's learned radar channels: a small point transformer gives each radar point 3 features in
# (0, 1), drawn as disks of radar_radius_px at its pixel and trained with the detector (instead of the fixed
# depth / velocity / SNR pseudo-image of rv_yolox). Same sizes and fusion block as rv_yolox.
_target_: radteach.models.yolox.YOLOX
num_classes: 1
size: cpu
depth: null
width: null
radar: true
radar_input: learned
radar_radius_px: 4
radar_width: null
fusion_hidden: null
fusion_kernels: [1]
