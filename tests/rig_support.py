"""Helpers of the rig tests: the fake Quanser package on sys.path and a stand-in controller."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

FAKE_PATH = str(Path(__file__).resolve().parent / "fake_quanser")


def use_fake_quanser():
    """Put the fake ``quanser`` package first on sys.path; return its ``FAKE`` world, reset."""
    if FAKE_PATH not in sys.path:
        sys.path.insert(0, FAKE_PATH)
    import quanser.hardware as hw

    assert Path(hw.__file__).resolve().is_relative_to(Path(FAKE_PATH)), hw.__file__
    hw.FAKE.reset()
    return hw.FAKE


class HoverPD:
    """A computed-torque PD on elevation and pitch (travel left free), tracking the plan's q2.

    Independent of heli_lib.control: it lets the rig tests exercise the loop and the safety
    layer with a controller whose behaviour they can reason about.
    """

    def __init__(self, plan, params=None, w2=3.0, w3=12.0, zeta=1.0):
        import heli_lib

        self.model = heli_lib.HelicopterModel(params or heli_lib.Parameters.default())
        self.plan = plan
        self.k2 = (w2 * w2, 2 * zeta * w2)
        self.k3 = (w3 * w3, 2 * zeta * w3)

    def reset(self):
        pass

    def step(self, t, q, dq):
        m = self.model
        y = self.plan.evaluate(t, 2)
        e2, de2 = q[1] - y[1, 0], dq[1] - y[1, 1]
        a = np.zeros(3)
        a[1] = y[1, 2] - self.k2[0] * e2 - self.k2[1] * de2
        a[2] = -self.k3[0] * q[2] - self.k3[1] * dq[2]
        Q = m.mass_matrix(q) @ a + m.gravity_vector(q) + m.coriolis_matrix(q, dq) @ dq
        B = m.input_matrix(q)[1:, :]
        F = np.linalg.solve(B, Q[1:])
        return float(F[0]), float(F[1])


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
