# Late fusion: PointNet + temporal conv over the points, beside a micro-Doppler CNN over the spectrogram.
_target_: radteach.models.doppler_students.FusionStudent
width: 32                    # point encoder
spec_width: 8                # spectrogram CNN
doppler_bins: 64             # velocity bins (radar.microdoppler.nfft)
temporal: conv               # conv | gru
dropout: 0.3
