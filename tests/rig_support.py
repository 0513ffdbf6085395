"""Helpers of the rig tests: the fake Quanser package on sys.path, a flatness run, faults."""
from __future__ import annotations

import sys
from pathlib import Path

FAKE_PATH = str(Path(__file__).resolve().parent / "fake_quanser")


def use_fake_quanser():
    """Put the fake ``quanser`` package first on sys.path; return its ``FAKE`` world, reset."""
    if FAKE_PATH not in sys.path:
        sys.path.insert(0, FAKE_PATH)
    import quanser.hardware as hw

    assert Path(hw.__file__).resolve().is_relative_to(Path(FAKE_PATH)), hw.__file__
    hw.FAKE.reset()
    return hw.FAKE


def flatness_run(tmp_path, preset, kind="quanser", duration=None, wrap=None, takeoff_time=6.0,
                 overrun="log", deadline=None, config=None, clock=None, params=None, **rig_kw):
    """Fly ``preset`` (a Reference) on a rig; returns (result, columns, meta, rig).

    ``wrap(controller) -> controller`` lets a test inject faults into the controller;
    ``params`` are the controller's (default: the defaults), ``rig_kw`` go to ``connect``
    (the sim rig's ``params`` are its true plant's).
    """
    from heli_lib import Parameters
    from heli_lib.control.controller import FlatnessController
    from heli_lib.rig import RigConfig, connect
    from heli_lib.rig.loop import LOG_COLUMNS, Loop
    from heli_lib.rig.plan import FlightPlan
    from heli_lib.runlog import RunLog, read_run

    cfg = config or RigConfig.example()
    rig = connect(kind, cfg, **rig_kw)
    plan = FlightPlan(preset, cfg.rest_angles[1], duration_preset=duration,
                      takeoff_time=takeoff_time)
    params = Parameters.default() if params is None else params
    actuator = params.actuator.on_rig(cfg.motors)
    ctl = FlatnessController(params, plan, actuator=actuator)
    if wrap is not None:
        ctl = wrap(ctl)
    path = tmp_path / "run.csv"
    log = RunLog(path, extra_columns=LOG_COLUMNS, meta={"plan": plan.to_dict()})
    extra = {} if clock is None else {"clock": clock}
    result = Loop(rig, ctl, plan, actuator, log=log, overrun=overrun, deadline=deadline,
                  **extra).run()
    cols, meta = read_run(path)
    return result, cols, meta, rig


class Faulty:
    """Wraps a controller; from ``t_fault`` on, ``fault(t, F)`` decides the thrusts it
    commands (through the inner controller's actuator)."""

    def __init__(self, inner, t_fault, fault, use_inner=True):
        self.inner, self.t_fault, self.fault = inner, t_fault, fault
        self.use_inner = use_inner   # False: the inner controller is not asked after t_fault
        self.calls_after = 0

    def reset(self):
        self.inner.reset()

    def applied(self, V_b, V_f):
        self.inner.applied(V_b, V_f)

    def sample(self, t, q, dq, yd=None):
        act = self.inner.actuator
        if t >= self.t_fault and not self.use_inner:
            self.calls_after += 1
            return act.command(*self.fault(t, None))
        cmd = self.inner.sample(t, q, dq, yd)
        if t >= self.t_fault:
            self.calls_after += 1
            return act.command(*self.fault(t, (cmd.F_b, cmd.F_f)))
        return cmd
