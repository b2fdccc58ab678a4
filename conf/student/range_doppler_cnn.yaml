# Per-frame CNN over the track's range-Doppler crop (the seed paper kept these maps), temporal conv over the window.
_target_: radteach.models.doppler_students.RangeDopplerCnn
width: 8                     # channels of the first conv (cost grows as width²; 8 keeps a 2-core CPU run short)
doppler_bins: 64             # D of the crops (the radar's loops per frame)
range_bins: 16               # R of the crops (2 x track_frames' rd_half_range_bins)
dropout: 0.2
