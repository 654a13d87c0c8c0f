"""``place-by-touch``: simulate, collect, train (and fit error heads), calibrate, evaluate, inject faults, run over ROS 2.

Every subcommand lives in its own module and imports its heavy dependencies (torch, pybullet,
rclpy) only when it runs, so ``--help`` is instant. A user error is one ``error:`` line naming the
argument (exit 2); with ``--json`` it is ``{"error": {"code", "message"}}`` on stdout, which then
holds exactly one JSON object whatever happens. Progress and logs go to stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

from apps.cli import calibrate, collect, demo, evaluate, faults, fit_head, ros, train
from apps.cli.common import UserError

COMMANDS = (demo, collect, train, fit_head, calibrate, evaluate, faults, ros)


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of printing usage and exiting on a bad argument."""

    def error(self, message: str):
        raise UserError(message)


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="place-by-touch", description="Place a grasped object upright by touch (Lach, Funk et al., 'Placing by Touching').")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    for module in COMMANDS:
        module.add_parser(sub)
    return ap


def _fail(message: str, code: str, as_json: bool, status: int) -> int:
    if as_json:
        print(json.dumps({"error": {"code": code, "message": message}}))
    print(f"error: {message}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    as_json = "--json" in argv
    try:
        if argv[:1] == ["ros"] and argv[1:2] in (["skill"], ["sim"]):  # node arguments are ROS's, not ours
            return ros.run_node(argv[1], argv[2:])
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except UserError as exc:
        return _fail(str(exc), exc.code, as_json, 2)
    except KeyboardInterrupt:
        return _fail("interrupted", "interrupted", as_json, 130)
    except SystemExit as exc:  # --help and argparse's own exits
        return int(exc.code or 0)
    except Exception as exc:  # a bug: no traceback for the user unless asked for
        if os.environ.get("PLACE_BY_TOUCH_DEBUG"):
            raise
        return _fail(f"internal error ({type(exc).__name__}: {exc}); set PLACE_BY_TOUCH_DEBUG=1 for the traceback",
                     "internal_error", as_json, 1)


if __name__ == "__main__":
    sys.exit(main())
