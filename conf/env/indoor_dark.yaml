# The same room at night with the lights off: only the light through a door (about 0.1 lx). Only the light level
# differs from indoor_normal. At 0.1 lx the webcam's longest exposure at its highest gain gives an SNR below 1
# (DESIGN.md: 0.65 for a mid-grey surface), so the frames are dark noise: the papers' night scenes, where only the
# radar sees a person (experiments/fusion_tables.md, session 14). indoor_lowlight (2 lx) is dim, not dark.
name: indoor_dark
tags: [indoor, dark]
description: 6 x 8 m room at night, lights off (about 0.1 lx)
lux: 0.1
region_x_m: [-2.2, 2.2]
region_y_m: [1.5, 6.0]
room:
  outdoor: false
  width_m: 6.0
  depth_m: 8.0
  height_m: 3.0
  wall_reflection: 0.25
  back_wall_reflection: 0.39
  floor: tiles
  floor_reflectance: 0.45
  wall_reflectance: 0.7
  furniture:
    - [-2.6, 6.5, 0.8, 0.6, 1.8, 0.17]
    - [2.4, 3.0, 0.6, 1.2, 0.75, 0.17]
  pillars: []
