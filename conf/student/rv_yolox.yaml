# RV-YOLOX: YOLOX plus a radar CSPDarknet on the radar pseudo-image (radteach.data.radar_image); at each of the
# three scales F_image · W1 ReLU(W0 sigmoid(F_radar)) re-weights the image features. Same sizes as yolox.
_target_: radteach.models.yolox.YOLOX
num_classes: 1
size: cpu
depth: null
width: null
radar: true
radar_width: null            # the radar backbone's width multiplier (null: the image backbone's)
fusion_hidden: null          # W0's output channels per kernel (null: half the radar stage's channels)
fusion_kernels: [1]          # W0's parallel conv kernels, concatenated; [1, 3, 5]: RV-YOLOX's multi-scale block
