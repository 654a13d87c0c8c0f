# A second, smaller pad layout (8 x 8 taxels at 4 mm pitch, 32 mm square, rows along x_G) to show
# that estimators, the sensor model and training follow the profile. No model is shipped for it.
name: tactile_8x8
description: generic 8x8 piezo-resistive pad, 4 mm pitch, rows along x_G
layout:
  rows: 8
  columns: 8
  pitch: 0.004
  row_axis: {left: +x, right: -x}
  column_axis: -z
normalisation:
  raw_max: 1023
  inverted: false
model:
  contact: winkler
  supersample: 4
  shear_crosstalk: 0.3
  misalignment_deg: {left: [1.0, -1.0], right: [0.5, 0.5]}
  misalignment_random_deg: 0.3
  taxel_stiffness: 15000.0
  transfer: hyperbolic
  half_scale_force: 0.3
  pad_gain: {left: 0.9, right: 0.9}
  gain_spread: 0.05
  crosstalk_sigma: 0.2
  noise_std: 0.001
  bits: 10
randomisation:
  misalignment_deg: 2.0
  taxel_stiffness: [0.5, 2.0]
  half_scale_force: [0.5, 2.0]
  pad_gain: [0.7, 1.3]
