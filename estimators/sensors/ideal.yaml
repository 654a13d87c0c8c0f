# The idealised Myrmex model of the project's first build, kept for comparison (--sensor ideal):
# an aligned pad whose image is the gap-based indentation scaled to the contact force, linear
# readout with a soft knee, mild blur, gain spread and noise.
name: ideal
description: Myrmex 16x16 (5 mm pitch), idealised ray model (no misalignment, linear readout)
layout:
  rows: 16
  columns: 16
  pitch: 0.005
  row_axis: -z
  column_axis: {left: +x, right: -x}
normalisation:
  raw_max: 4095
  inverted: true
model:
  contact: ideal
  supersample: 4
  shear_crosstalk: 0.3
  compliance: 0.001
  transfer: linear
  full_scale_force: 1.5
  saturation_knee: 0.8
  gain_spread: 0.08
  crosstalk_sigma: 0.6
  noise_std: 0.004
  bits: 12
randomisation: {}
