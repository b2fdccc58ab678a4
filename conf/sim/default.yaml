# Simulator settings (schema: radteach.sim.settings.SimSettings). Units: SI, angles in degrees where named _deg.
seed: 0
duration_s: 20.0
num_people: [1, 3]           # an int, or [min, max] drawn uniformly
height_m: [1.5, 1.95]
activity_mix:                # relative frequency of each activity segment
  walking: 0.40
  running: 0.20
  falling: 0.15
  unknown: 0.25
walking_speed_mps: [0.7, 1.7]
running_speed_mps: [2.5, 4.5]
walking_s: [2.0, 6.0]        # duration of one walking segment
running_s: [1.5, 4.0]
unknown_s: [2.0, 5.0]
fall_s: [0.8, 1.5]           # loss of balance to impact
lying_s: [1.0, 3.0]          # on the floor after a fall, before getting up
gt_rate_hz: 50.0             # ground-truth sampling rate on the reference clock
radar:
  cfg: null                  # a .cfg path; null: radteach/profiles/iwr6843isk_default.cfg
  model: IWR6843ISK
  board: iwr6843isk          # antenna table when the cfg has no antGeometry lines
  position_m: [0.0, 0.0, 1.0]  # world position of the array centre
  yaw_deg: 0.0
  pitch_deg: 0.0             # positive tilts boresight up
  roll_deg: 0.0
  capture: true              # false: no DCA1000 capture (a camera-only session: teacher training, 4x faster)
  link:
    tx_power_dbm: 12.0
    tx_gain_dbi: 7.0
    rx_gain_dbi: 7.0
    beamwidth_az_deg: 110.0
    beamwidth_el_deg: 40.0
    pattern_floor_db: -20.0
    noise_figure_db: 12.0
    temperature_k: 290.0
    eirp_offset_db: 0.0
    adc_noise_power: 64.0    # thermal noise per complex ADC sample (counts^2): sets the receiver gain
  clutter:
    patch_m: 0.35
    sigma0: 0.05
    specular_exponent: 4.0
    seed_offset: 17
  ghost: false               # multipath ghost of each person mirrored in the nearest side wall
camera:
  fps: 15.0
  clock_offset_s: 0.12       # t_radar = t_camera + clock_offset_s (the true offset)
  offset_error_s: 0.0        # error of the offset written to session.json (what a real sync gets wrong)
  jitter_s: 0.004            # std of the frame-time jitter on the camera's clock
  width: 320
  height: 240
  hfov_deg: 70.0
  dist: [-0.05, 0.01, 0.0, 0.0, 0.0]   # k1 k2 p1 p2 k3
  offset_m: [0.06, 0.0, 0.05]          # camera position relative to the radar, radar frame (x right, y fwd, z up)
  yaw_deg: 1.5               # small mounting misalignment relative to the radar boresight
  pitch_deg: -1.0
  roll_deg: 0.5
  format: video              # video (MJPG .avi) or png (image folder)
  jpeg_quality: 95
