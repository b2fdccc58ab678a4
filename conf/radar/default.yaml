# Radar DSP settings (schema: radteach.radar.pipeline.RadarSettings). Units: SI.
board: iwr6843isk          # antenna table when the cfg has no antGeometry lines: iwr6843isk | iwr6843aop | iwr6843ods
range_window: hann         # rect | hann | hamming | blackman | blackmanharris
doppler_window: hann
clutter_removal: true      # subtract the mean over loops (static returns; a person standing still too)
clutter_map_s: null        # with clutter_removal false: subtract a running map of the static returns with this time
                           # constant (s) instead; walls vanish, a person who stops stays visible for about this long
min_range_m: 0.3           # drop detections closer than this (DC leakage)
max_range_m: null          # null: up to the cfg's maximum range
cfar:
  method: CA               # CA | CASO | CAGO | OS
  guard: [2, 2]            # guard cells per side (doppler, range)
  train: [4, 8]            # training cells per side (doppler, range)
  pfa: 1.0e-5              # designed false-alarm probability per cell (used when offset_db is null)
  offset_db: null          # threshold = noise estimate + offset_db (TI style), instead of pfa
  os_rank: 0.75            # OS-CFAR: k = round(os_rank * N)
  peak_grouping: false     # true: keep only local maxima of the 3x3 neighbourhood (one point per peak)
angle:
  method: fft              # fft | capon
  az_fft: 64
  el_fft: 32
  interpolate: true
  capon_az_deg: [-70.0, 70.0, 1.0]
  capon_el_deg: [-40.0, 40.0, 2.0]
  capon_loading: 0.01
cluster:
  eps: 0.35                # DBSCAN neighbourhood (m)
  min_samples: 3
  velocity_weight: 0.25    # 1 m/s of radial velocity counts as 0.25 m
  use_z: true
  z_weight: 0.5
  min_points: 3
tracker:
  dim: 2                   # 2: constant velocity on the ground plane; 3: in 3D
  process_noise: 1.0       # white-acceleration spectral density (m^2/s^3)
  measurement_noise: 0.1   # std per axis (m)
  gate_chi2: null          # null: chi-square 99 % quantile
  birth_hits: 3            # confirm after M hits ...
  birth_window: 5          # ... within the first N updates
  max_misses: 5            # delete after K consecutive misses
  initial_velocity_std: 2.0
microdoppler:
  gate_m: 0.3              # range gate half-width around the track (m)
  nperseg: 32             # STFT window (loops); windows never cross a frame gap
  noverlap: 24
  nfft: 64
  window: hann
