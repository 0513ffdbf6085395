"""``heli generate``: regenerate the numeric modules from the symbolic derivation."""
from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("generate", help="regenerate heli_lib/generated from the symbolic model",
                       description="Derive the model symbolically and rewrite heli_lib/generated.")
    p.add_argument("--check", action="store_true", help="only report stale files (exit 1 if any)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from ..symbolic.codegen import main

    return main(["--check"] if args.check else [])
