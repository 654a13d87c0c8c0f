"""pybullet, imported with its build-time banner kept off stdout (``--json`` prints one object)."""

from sim_harness.quiet import c_stdout_to_stderr

with c_stdout_to_stderr():
    import pybullet

p = pybullet
__all__ = ["p"]
