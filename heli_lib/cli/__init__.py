"""The ``heli`` command: one entry point, a subcommand per task.

Each subcommand lives in a module of this package that defines ``register(subparsers)``;
the module is imported only when ``heli`` starts, and only what the subcommand runs is
loaded (the rig loop never imports SymPy).
"""
from __future__ import annotations

import argparse
import gc
import importlib
import sys

from .. import __version__

# Modules that add subcommands, in the order they appear in ``heli --help``.
SUBCOMMAND_MODULES = ("generate", "sim", "rig", "identify")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="heli",
        description="Model, simulate and control the Quanser 3-DOF laboratory helicopter.",
    )
    parser.add_argument("--version", action="version", version=f"heli_lib {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        try:
            mod = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            continue
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``heli``; returns the exit status (0 ok, 1 run failed, 2 usage error).

    Without ``argv`` (the ``heli`` program itself: the process ends when this returns) the
    objects left are frozen for the cycle collector before returning: its last pass at
    interpreter exit would walk every object of NumPy, Numba and Matplotlib to free
    nothing the exit does not free anyway (a fifth of a second after ``heli sim``). A
    caller that passes ``argv`` and goes on keeps its collector as it was.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("heli: interrupted", file=sys.stderr)
        return 130
    finally:
        if argv is None:
            gc.freeze()
