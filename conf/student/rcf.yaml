# RCF-style camera–radar Faster R-CNN (radteach.models.rcf): faster_rcnn plus (1) radar proposals, the boxes of the
# frame's radar clusters (their 3D extent with a margin, projected through the calibration: fusion_det.radar_proposals)
# added to the RPN's own, and (2) per proposal a radar feature, RoIAlign of the radar pseudo-image (depth, velocity,
# SNR) and statistics of the radar points inside the box (count, mean and spread of radial velocity, mean range,
# largest SNR) and a micro-Doppler patch at the points' range, fused with the image RoI feature
# (h + ReLU(W [h; MLP(r)])) before the box predictor.
_target_: radteach.models.rcf.FasterRCNNDetector
num_classes: 1
size: cpu
depth: null
width: null
backbone: cspdarknet
weights: null
radar: true
radar_proposals: true        # radar cluster boxes as extra proposals
radar_features: true         # the radar RoI feature and fusion block
radar_scale: [5.0, 15.0, 40.0]   # divisors of the point statistics: velocity (m/s), range (m), SNR (dB)
radar_doppler_frames: 8      # per proposal a micro-Doppler patch: the Doppler profiles of the last 8 radar frames'
                             # range-Doppler maps (0.4 s at 20 Hz) at the range of its radar points (0: none)
doppler_gate_m: 0.3          # range gate of the patch about the proposal's radar points (m)
anchor_sizes: null
aspect_ratios: [1.0, 2.0, 3.0]
rpn_pre_nms_top_n: [1000, 500]
rpn_post_nms_top_n: [500, 250]
rpn_batch_size: 256
box_batch_size: 128
bn_momentum: 0.1
