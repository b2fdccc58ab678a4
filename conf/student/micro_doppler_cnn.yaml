# The RCF paper's kind of classifier: a 2D CNN over the track's micro-Doppler spectrogram [time, doppler].
_target_: radteach.models.doppler_students.MicroDopplerCnn
width: 16
doppler_bins: 64             # velocity bins (radar.microdoppler.nfft)
dropout: 0.2
