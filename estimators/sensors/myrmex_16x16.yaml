# Myrmex tactile pads as on the paper's TIAGo: 16 x 16 taxels, 5 mm pitch, 12-bit readout.
# The model section is the simulator's realistic pad (sim_harness/pad_model.py), calibrated against
# the real recordings in shared/real_myrmex (place-by-touch calibrate --fit); docs/sensor_model.md
# gives every value's source.
name: myrmex_16x16
description: Myrmex 16x16 (5 mm pitch), calibrated realistic pad model
layout:
  rows: 16
  columns: 16
  pitch: 0.005
  row_axis: -z                           # row 0 at the fingertips
  column_axis: {left: +x, right: -x}     # identical sensors facing each other
normalisation:
  raw_max: 4095
  inverted: true                         # the driver reports 4095 for no load
model:
  contact: winkler
  supersample: 4
  shear_crosstalk: 0.3                   # kept from the ideal model (table contacts visible at constant grip)
  misalignment_deg: {left: [4.58, -4.09], right: [0.20, -0.80]}   # deg about the pad's x and z axes, fit
  misalignment_random_deg: 0.38          # deg, per grasp, fit
  taxel_stiffness: 9965.0                # N/m per taxel (25 mm^2), fit
  transfer: hyperbolic
  half_scale_force: 0.400                # N on one taxel for half scale, fit
  pad_gain: {left: 0.451, right: 0.985}  # fit (the real right pad reads several times the left)
  gain_spread: 0.08
  crosstalk_sigma: 0.305                 # taxels, fit
  offset_fraction: 0.012                 # measured: unloaded taxels with a static offset in [0.02, 0.05]
  offset_range: [0.02, 0.05]
  noise_std: 0.00012                     # measured on unloaded taxels (object_hold.npz)
  noise_relative: 0.004                  # measured on loaded taxels of the static hold
  stuck_taxels:                          # measured: raw corner (15, 15) of the right pad, our (0, 15)
    - {pad: right, row: 0, column: 15, value: 0.65}
  bits: 12
randomisation:                           # collect (default): one draw per hand-over
  misalignment_deg: 1.0
  taxel_stiffness: [0.5, 2.0]
  half_scale_force: [0.6, 1.6]
  pad_gain: [0.7, 1.4]
  edge_gain_scale: [0.5, 2.0]
  crosstalk_sigma: [0.1, 0.5]
  offset_fraction: [0.0, 0.03]
  stuck_taxels: [0, 2]
  stuck_value: [0.3, 0.9]
