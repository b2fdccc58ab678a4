# point_tcn for camera-labelled radar tracks: the track's ground speed is one more frame statistic.
# Inputs: points / mask and speed (radteach.data.labeled); RadHAR windows have no speed, use point_tcn there.
defaults:
  - point_tcn
  - _self_

track_speed: true
