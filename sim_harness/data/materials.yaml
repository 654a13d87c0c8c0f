# Materials of the object library and how their faces press on the pad's compliant layer
# (sim_harness/materials.py). Local layer stiffness is scaled by 1 + edge_gain * exp(-d / edge_length)
# at a point d metres from the boundary of the object face it touches.
materials:
  pla:
    edge_gain: 5.41
    edge_length: 0.00213
    source: >-
      Calibrated: fitted together with the pad model against the 12 real Myrmex recordings of the
      3D-printed PLA cuboid (place-by-touch calibrate --fit; docs/sensor_model.md).
  glass:
    edge_gain: 5.41
    edge_length: 0.00213
    source: >-
      Rigid like PLA (a rigid punch on the pad's elastic layer); taken from the PLA fit, not measured.
  metal:
    edge_gain: 5.41
    edge_length: 0.00213
    source: Rigid like PLA; taken from the PLA fit, not measured.
  plastic:
    edge_gain: 5.41
    edge_length: 0.003
    source: >-
      Thin-walled bottles (HDPE, PET): the face between the walls yields a little. PLA's gain with a
      longer decay; guessed between PLA and cardboard, not measured.
  cardboard:
    edge_gain: 6.0
    edge_length: 0.004
    source: >-
      Paper boxes "create more distinct lines (one at each edge)" (paper, Sec. V-D): the face yields
      between the walls, so the edge emphasis (gain x length, 24 mm) is twice PLA's (11.5 mm). The
      4 mm decay is the tactile-realism experiment's guess; not calibrated (no real box recordings).
