"""pybullet, imported with its build-time banner (printed on stderr) discarded: a CLI error stays
one ``error:`` line, and nothing of it can reach stdout, where ``--json`` prints one object."""

from sim_harness.quiet import c_stderr_discarded, c_stdout_to_stderr

with c_stderr_discarded(), c_stdout_to_stderr(discard=True):
    import pybullet

p = pybullet
__all__ = ["p"]
