# point_tcn for camera-labelled radar tracks: the track's ground speed is one more frame statistic.
# Inputs: points / mask and speed (radteach.data.labeled); RadHAR windows have no speed, use point_tcn there.
_target_: radteach.models.point_tcn.PointStatsTcn
width: 32                    # temporal channels: 2 x width
depth: 3                     # residual blocks, dilations 1, 2, 4
kernel: 5                    # frames
dropout: 0.2
point_encoder: true          # PointNet branch beside the statistics
summary: true                # window statistics and FFT magnitudes beside the pooled TCN output
attention: false
centre_frames: 3             # the head also reads the TCN output over the 3 middle frames, where the label sits
                             # (validation +0.001 / +0.016 / +0.004 on 3 draws, test 0.000 on average; paper_tables.md)
frame_head: true             # per-frame logits too, trained with system.frame_loss > 0 (har_indoor: 0.5)
fft_bins: 8
fft_stats: [cz, v_mean]      # frame statistics whose spectra (fft_bins each) the window summary carries
intensity_db: [28.6, 3.5]    # (mean, std) used to standardise the SNR column (dB)
track_speed: true
