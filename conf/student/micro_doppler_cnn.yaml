# The RCF paper's kind of classifier: a 2D CNN over the track's micro-Doppler spectrogram [time, doppler].
_target_: radteach.models.doppler_students.MicroDopplerCnn
width: 8                     # channels of the first conv (cost grows as width²; 8 keeps a 2-core CPU run short)
doppler_bins: 64             # velocity bins (radar.microdoppler.nfft)
dropout: 0.2
