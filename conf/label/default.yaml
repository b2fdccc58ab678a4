# Correlation labeler settings (schema: radteach.label.labeler.LabelSettings). Units: SI.
# Build with radteach.config.to_settings(LabelSettings, cfg.label, "label").
window: 15                  # n: camera frames per sliding correlation window (>= 3; n - 1 displacements, Eqs. 7-8)
assign: hungarian           # hungarian: global one-to-one per window on |r| and distance | paper: max |r| per radar track
min_abs_r: 0.2              # smallest correlation score (r, or |r|) that associates a moving pair, 0..1
abs_r: false                # hungarian: score |r| as the paper; false: signed r (opposite motion never matches)
use_distance: true          # hungarian: add the ground distance to the cost and gate pairs on max_distance_m
max_distance_m: 1.0         # largest mean ground distance camera vs radar over a window (m); also the gate of still pairs
distance_weight: 0.5        # cost = (1 - score) + distance_weight * distance / max_distance_m
still: gate                 # a pair where either track barely moves: gate (associate by position) | gate_both (not
                            # when one clearly moves, >= 2 x min_motion_mps, and the other does not) | unlabeled
min_motion_mps: 0.25        # a track moves if the speed implied by its position spread over a window >= this (m/s)
smooth_windows: true        # the windows around a frame vote on its partner (false: one window decides)
streaming: false            # causal mode: alignment and decisions never look ahead
max_extrapolation_s: 0.2    # furthest a radar position is extrapolated from a sample with its velocity (s, Eq. 1)
max_gap_s: 0.5              # longest step interpolated across in radar tracks, camera tracks and camera frame times (s)
estimate_offset: false      # estimate a residual camera-minus-radar clock offset and remove it
offset_range_s: 0.5         # search the offset in +-this (s)
offset_step_s: null         # trial offset step (s); null: the camera's median frame period
label_smoothing_s: 0.0      # average class probabilities along a radar track over this window (s; 0 = off)
extend_s: 0.0               # a pair, once associated, also labels the radar track's undecided frames up to this far (s)
                            # from its nearest decision where the two tracks stay within max_distance_m (0 = off)
