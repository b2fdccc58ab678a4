# Per-frame point statistics + PointNet encoder -> dilated residual TCN, window summary in the head.
_target_: radteach.models.point_tcn.PointStatsTcn
width: 32                    # temporal channels: 2 x width
depth: 3                     # residual blocks, dilations 1, 2, 4
kernel: 5                    # frames
dropout: 0.2
point_encoder: true          # PointNet branch beside the statistics
summary: true                # window statistics and FFT magnitudes beside the pooled TCN output
attention: false             # attention pooling over time beside mean and max
centre_frames: 0             # > 0: the head also reads the TCN output averaged over this many middle frames
frame_head: false            # per-frame logits too, trained with system.frame_loss > 0
fft_bins: 8
fft_stats: [cz, v_mean, ex, ez]  # the frame statistics whose spectra (fft_bins each) the window summary carries; the
                             # extents' (a jumping jack's arms and legs) lift RadHAR's validation to 0.9910 from
                             # 0.9856 with [cz, v_mean] (3 seeds; experiments/radhar.md, session 7)
intensity_db: [28.6, 3.5]    # (mean, std) used to standardise intensities (RadHAR's training split)
