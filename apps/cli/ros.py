"""``place-by-touch ros``: the ROS 2 nodes and a client that needs no rclpy code."""

from __future__ import annotations

import argparse

from apps.cli.common import UserError

NODES = ("skill", "sim")


def add_parser(sub) -> None:
    r = sub.add_parser("ros", help="ROS 2: the skill node, the simulator node, and a client",
                       description="Run a node (skill, sim), or talk to running ones (place, sim-call).")
    rs = r.add_subparsers(dest="ros_command", required=True, metavar="ROS_COMMAND")
    for name, what in (("skill", "the PlaceByTouch skill node"), ("sim", "the simulated robot as a ROS 2 robot")):
        n = rs.add_parser(name, help=what, add_help=False, description=f"{what}; parameters after --ros-args -p name:=value")
        n.add_argument("ros_args", nargs=argparse.REMAINDER, help="--ros-args -p name:=value -r from:=to ...")
        n.set_defaults(func=_run_node, node=name)
    p = rs.add_parser("place", help="send a PlaceByTouch goal to the skill node, print feedback and the result")
    p.add_argument("--estimator", default=None, help="estimator for this goal (default: the node's parameter)")
    p.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for the result")
    p.add_argument("--namespace", default="", help="namespace of the skill node (e.g. /robot1)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_run_client, client="place")
    c = rs.add_parser("sim-call", help="call a service of the simulator node")
    c.add_argument("service", choices=["handover", "judge"], help="handover: a new hand-over; judge: the physics verdict")
    c.add_argument("--namespace", default="")
    c.add_argument("--timeout", type=float, default=30.0)
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_run_client, client="sim-call")


def _run_node(a: argparse.Namespace) -> int:
    return run_node(a.node, list(a.ros_args))


def run_node(node: str, args: list[str]) -> int:
    """Run node ``skill`` or ``sim`` with ROS arguments (``--ros-args -p name:=value ...``)."""
    if any(x in ("-h", "--help") for x in args[:1]) or args[:2] in (["--ros-args", "-h"], ["--ros-args", "--help"]):
        from apps.ros_parameters import help_text

        print(help_text(node))
        return 0
    if args and args[0] != "--ros-args":
        raise UserError(f"argument ros_args: node arguments go after --ros-args (e.g. --ros-args -p estimator:=pca), got {args[0]!r}")
    if node == "skill":
        from apps.ros_skill import main
    else:
        from apps.ros_sim import main
    return main(["place-by-touch", *args])


def _run_client(a: argparse.Namespace) -> int:
    from apps.ros_client import run

    return run(a)
