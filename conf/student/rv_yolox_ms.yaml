# RV-YOLOX with the paper's multi-scale fusion block: W0 is three parallel convs (1x1, 3x3, 5x5) on the radar
# features, concatenated, so a radar point also weighs the image features up to 2 cells around it (±16 px at
# stride 8 to ±64 px at stride 32). Otherwise rv_yolox. `fusion_det.students=[yolox,rv_yolox_ms]`. Measured level
# with rv_yolox over two training seeds a draw (experiments/fusion_tables.md, session 18).
_target_: radteach.models.yolox.YOLOX
num_classes: 1
size: cpu
depth: null
width: null
radar: true
radar_width: null
fusion_hidden: null
fusion_kernels: [1, 3, 5]
