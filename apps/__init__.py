"""Entry points: the ``place-by-touch`` command line and the ROS 2 nodes.

These are the composition roots: they alone may import every room (estimators, motion,
place_skill, trees, sim_harness); no other room imports them.
"""
