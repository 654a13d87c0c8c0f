"""Calibration of the simulated pads against real Myrmex recordings (``place-by-touch calibrate``).

``real_data`` reads the recordings and maps them onto our taxel layout, ``statistics`` computes the
comparison statistics of one pad image pair, ``labels`` derives what the recordings' tracker and
joint states say about the object's axis, ``compare`` runs simulated hand-overs of the same object
and writes the side-by-side table and histograms, ``fit`` searches the pad-model parameters.
"""
