"""Command-line options that several ``heli`` commands share, defined once."""
from __future__ import annotations

import argparse

__all__ = ["add_controller_options"]


def add_controller_options(p: argparse.ArgumentParser) -> None:
    """``--controller`` and ``--estimator``, as ``heli sim`` and ``heli run`` take them.

    >>> p = argparse.ArgumentParser(); add_controller_options(p)
    >>> vars(p.parse_args(["--controller", "lqr"]))
    {'controller': 'lqr', 'estimator': 'observer'}
    """
    p.add_argument("--controller", default="flatness", choices=("flatness", "lqr"),
                   help="flatness: the paper's controller (default); lqr: LQR with integral "
                        "action on the hover linearisation")
    p.add_argument("--estimator", default="observer", choices=("observer", "differentiator"),
                   help="observer: model-based Kalman observer on the applied voltages "
                        "(default); differentiator: filtered differentiation of the angles")
