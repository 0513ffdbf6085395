"""The real-time loop: every sample read, check, estimate, control, limit, write, log.

One sample of :meth:`Loop.run`; the middle is the sample step the simulator takes too
(:class:`heli_lib.sampling.SampleStep`)::

    t, q_meas = rig.read()                        # blocks on the sample clock
    safety.check_measurement(q_meas)              # finite, no encoder jump, inside the envelope
    q, dq     = estimator.update(q_meas, V)       # angles and rates for the controller
    safety.check_rates(dq)
    cmd       = controller.sample(t, q, dq)       # Command: thrusts, voltages, limits
    V         = safety.limit(scale(t) * cmd.V)    # finite, limited, slew-limited volts
    rig.write(V)
    controller.applied(V)                         # anti-windup sees the slew limit and ramps
    supervisor.check(...)                         # take-off, saturation, tracking
    log.write(...)                                # every sample, flushed every few

``scale(t)`` is the plan's ramp-down times a soft landing's ramp. During a soft landing the
controller gets the landing's reference as ``yd`` (:class:`~heli_lib.rig.supervisor.LandingPath`)
and the log's ``q1_ref``, ``q2_ref`` show it. The log's ``V_b``, ``V_f``
are the voltages applied, ``F_b``, ``F_f`` their thrusts (the actuator's K_f), the
``*_cmd`` columns the controller's command and ``limited`` what limited it
(:data:`heli_lib.runlog.COMMAND_COLUMNS`).

The compute time (from the sample's arrival to the voltage written) is measured every sample
with ``time.perf_counter``; a sample whose compute time exceeds the ``deadline`` (default:
the sample time) is a deadline miss. The ``overrun`` policy decides what a miss does:
``"log"`` counts it and faults only after ``max_overruns`` consecutive misses (from the rig
file), ``"stop"`` faults at the first.

Whatever ends the run (the plan is done, a fault, an exception in the controller, Ctrl-C),
the loop writes 0 V at once, then stops the rig and closes the log with the status and the
reason. The one exception is a fault of the supervisor (:mod:`heli_lib.rig.supervisor`) with
the body in the air: the loop lands softly first (down to the table along a landing path,
then the voltages ramped to 0 V), then ends with the fault's status and reason.

Examples
--------
>>> import math
>>> from heli_lib import Parameters
>>> from heli_lib.rig import connect
>>> from heli_lib.sampling import ThrustLaw
>>> class Plan:                       # a stand-in plan: 20 ms of sitting still
...     duration = 0.02
...     def evaluate(self, t, order=0): return np.zeros((2, 1))
...     def phase(self, t): return "flight" if t < self.duration else "done"
...     def output_scale(self, t): return 1.0
>>> rig = connect("sim", speedup=math.inf)
>>> act = Parameters.default().actuator
>>> hold = ThrustLaw(lambda t, q, dq: (0.0, 0.0), act)      # constant (zero) thrust
>>> result = Loop(rig, hold, Plan(), act, startup_samples=5, supervisor=None).run()
>>> result.status, result.samples, rig.last_voltages
('complete', 20, (0.0, 0.0))
"""
from __future__ import annotations

import math
import time
import traceback
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from ..actuator import RAMP
from ..runlog import BASE_COLUMNS, COMMAND_COLUMNS
from ..sampling import RateEstimator, SampleStep, as_estimator
from .plan import LAND_MARGIN, LAND_RAMPDOWN, PHASES
from .safety import Safety, SafetyFault, startup_check
from .supervisor import LandingPath

__all__ = ["Loop", "RunResult", "OVERRUN_POLICIES", "LOG_COLUMNS", "COLUMNS"]

OVERRUN_POLICIES = ("log", "stop")
#: Columns the loop adds to the run log after the standard ones: the command beside what
#: was applied (:data:`heli_lib.runlog.COMMAND_COLUMNS`), the phase (index into
#: :data:`~heli_lib.rig.plan.PHASES`), the compute time and the deadline misses so far.
LOG_COLUMNS = COMMAND_COLUMNS + ("phase", "compute_us", "deadline_misses")
#: All columns of a rig log, in order.
COLUMNS = BASE_COLUMNS + LOG_COLUMNS


@dataclass
class RunResult:
    """How a run ended and how the loop kept time."""

    status: str                 # complete | fault | error | interrupted
    reason: str
    samples: int
    t_end: float
    fault_kind: str = ""
    deadline_misses: int = 0
    compute_us: dict = field(default_factory=dict)   # p50, p99, max of the compute time
    cycle_us: dict = field(default_factory=dict)     # the same for compute + logging
    startup: dict = field(default_factory=dict)
    traceback: str = ""         # where an exception came from (status "error")

    def to_dict(self) -> dict:
        return asdict(self)


def _stats(x: list[float]) -> dict:
    if not x:
        return {}
    a = np.asarray(x) * 1e6
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max()), "mean": float(a.mean()), "n": int(a.size)}


def _row(t, q, dq, ref, F, V, cmd, limited, phase, compute_us, misses) -> tuple:
    """One log row in the order of :data:`COLUMNS`."""
    return (t, q[0], q[1], q[2], dq[0], dq[1], dq[2], ref[0], ref[1], F[0], F[1], V[0], V[1],
            cmd[0], cmd[1], cmd[2], cmd[3], limited, phase, compute_us, misses)


class Loop:
    """Runs a controller on a rig along a plan (see the module docstring).

    Parameters
    ----------
    rig : Rig
        A rig from :func:`heli_lib.rig.connect` (not yet started).
    controller : Controller
        ``reset()``, ``sample(t, q, dq, yd=None) -> Command``, ``applied(V_b, V_f)``
        (:class:`heli_lib.sampling.Controller`).
    plan : FlightPlan or similar
        ``duration``, ``evaluate(t, order)``, ``phase(t)``, ``output_scale(t)``.
    actuator : Actuator
        The one the controller commands through (its K_f gives the applied thrusts in the
        log, its voltage limit the safety layer's).
    safety : Safety, optional
        Default: from the rig's configuration and the actuator.
    supervisor : Supervisor or None, optional
        Default: from the rig file's ``[supervisor]`` table; ``None`` for none.
    log : RunLog, optional
        Receives one row per sample (columns :data:`COLUMNS`).
    estimator : Estimator, optional
        ``reset(q0)`` and ``update(q_meas, V_applied) -> (q, dq)``
        (:class:`heli_lib.sampling.Estimator`; a ``VelocityEstimator`` is wrapped); default
        :class:`heli_lib.control.estimator.VelocityEstimator` at the rig's sample time.
    overrun : {"log", "stop"}
        Deadline-miss policy.
    deadline : float, optional
        Compute-time budget per sample, s (default: the sample time).
    status : callable, optional
        Called as ``status(dict)`` about ten times per simulated second.
    startup_samples : int
        Samples of the start-up check at 0 V (0.5 s at 1 kHz).
    clock : callable
        Seconds for compute-time measurement (``time.perf_counter``; tests pass a clock
        they control).
    """

    def __init__(self, rig, controller, plan, actuator, safety: Safety | None = None,
                 supervisor="config", log=None, estimator=None, overrun: str = "log",
                 deadline: float | None = None, status: Callable[[dict], None] | None = None,
                 startup_samples: int = 500, clock: Callable[[], float] = time.perf_counter):
        if overrun not in OVERRUN_POLICIES:
            raise ValueError(f"overrun policy must be one of {OVERRUN_POLICIES}, got {overrun!r}")
        if log is not None and tuple(log.columns) != COLUMNS:
            raise ValueError(f"Loop: the log's columns must be {COLUMNS}, got {log.columns}")
        self.rig, self.controller, self.plan, self.log = rig, controller, plan, log
        self.actuator = actuator
        cfg = rig.config
        self.safety = safety or Safety(cfg, rig.sample_time, actuator)
        if supervisor == "config":
            from .supervisor import Supervisor

            supervisor = Supervisor(cfg.supervisor, float(cfg.rest_angles[1]))
        self.supervisor = supervisor
        if estimator is None:
            from ..control.estimator import VelocityEstimator

            estimator = RateEstimator(VelocityEstimator(rig.sample_time))
        self.estimator = as_estimator(estimator)
        self.overrun = overrun
        self.deadline = float(deadline or rig.sample_time)
        self.max_overruns = cfg.safety.max_overruns
        self.status = status
        self.startup_samples = int(startup_samples)
        self.clock = clock
        self.compute: list[float] = []
        self.cycle: list[float] = []
        self.soft_landing_time = cfg.supervisor.soft_landing_time

    def run(self) -> RunResult:
        """Start the rig, fly the plan, and always end at 0 V with the rig stopped."""
        rig, log = self.rig, self.log
        self._misses = self._samples = 0
        self._t = 0.0
        self._last = None
        self._traceback = ""
        self._last_dq = (math.nan, math.nan, math.nan)
        self._landing: tuple | None = None     # (t, the fault, its LandingPath)
        status, reason, kind, startup = "complete", "plan finished", "", {}
        try:
            rig.start()
            self.safety.reset()
            startup = startup_check(rig, self.safety, self.startup_samples)
            rig.enable_motors()          # the amplifier only after the check at 0 V
            if self.supervisor is not None:
                self.supervisor.reset()
            self._fly()
            if self._landing is not None:      # a supervisor's fault, landed softly
                fault = self._landing[1]
                status, reason, kind = "fault", fault.reason, fault.kind
        except SafetyFault as exc:
            rig.zero_outputs()
            status, reason, kind = "fault", exc.reason, exc.kind
            if self._landing is not None:
                first = self._landing[1]
                reason = f"{first.reason}; during the soft landing: {exc.reason}"
                kind = first.kind
        except KeyboardInterrupt:
            rig.zero_outputs()
            status, kind = "interrupted", "interrupt"
            reason = "interrupted by the operator (Ctrl-C)"
        except Exception as exc:  # noqa: BLE001 - any failure must end at 0 V, then be reported
            rig.zero_outputs()
            status, reason, kind = "error", f"{type(exc).__name__}: {exc}", "exception"
            self._traceback = traceback.format_exc()
        finally:
            if self._landing is not None and status in ("interrupted", "error"):
                # what started the soft landing stays on record beside what ended it
                reason = f"{self._landing[1].reason}; during the soft landing: {reason}"
            rig.zero_outputs()
            rig.close()
        # A failed shutdown step fails the run, without hiding what stopped it.
        problems = list(getattr(rig, "shutdown_errors", ()))
        if problems:
            note = "; ".join(problems)
            if status == "complete":
                status, kind, reason = "error", "shutdown", f"shutdown failed: {note}"
            else:
                reason = f"{reason} (then during shutdown: {note})"
        result = RunResult(status, reason, self._samples, self._t, kind, self._misses,
                           _stats(self.compute), _stats(self.cycle), startup, self._traceback)
        if log is not None:
            if status != "complete" and self._last is not None:
                # The sample that failed, with the 0 V that answered it: the log ends where
                # the motors stopped.
                t, q = self._last
                try:
                    if self._landing is not None:         # the landing's reference
                        yd = self._landing[2].jets(t)
                        ref = (yd[0][0], yd[1][0])
                    else:
                        ref = self.plan.evaluate(t, 0)[:, 0]
                except Exception:  # noqa: BLE001 - the row is written whatever the plan does
                    ref = (math.nan, math.nan)
                nan4 = (math.nan,) * 4
                log.write(_row(t, q, self._last_dq, ref, (0.0, 0.0), (0.0, 0.0), nan4, 0,
                               PHASES.index("done"), math.nan, self._misses))
            log.close(status, result=result.to_dict(), rig=rig.info())
        return result

    def _soft_landing(self, t, q, dq, fault, sup):
        """``(path, ramp start, ramp end)`` of a soft landing that ``fault`` asked for at
        ``t``: down from where the body is to just above the table, travel held; then the
        voltages ramped to 0 V."""
        T = self.soft_landing_time
        path = LandingPath(t, q[0], q[1], sup.rest - LAND_MARGIN, T, dq2_start=dq[1])
        self._landing = (t, fault, path)
        return (path, t + T, t + T + LAND_RAMPDOWN)

    def _fly(self):
        rig, safety, plan, log = self.rig, self.safety, self.plan, self.log
        sup = self.supervisor
        perf = self.clock
        K_f = self.actuator.K_f
        limit = safety.limit_bits
        write = rig.write
        output_scale = plan.output_scale
        landing = None          # a soft landing: (its LandingPath, ramp start, ramp end)

        def actuate(t, cmd):
            s = output_scale(t)
            if landing is not None and t > landing[1]:
                s *= max(0.0, (landing[2] - t) / (landing[2] - landing[1]))
            v_b, v_f, bits = limit(s * cmd.V_b, s * cmd.V_f)
            write(v_b, v_f)
            return v_b, v_f, cmd.limited | bits | (RAMP if s < 1.0 else 0)

        def recover(t, q, dq, fault):
            # a controller that refuses to go on but still flies (the hand-over's PID, before
            # a hover that has not settled) gets the soft landing of a supervisor's fault
            nonlocal landing
            if landing is not None or sup is None:
                raise fault
            landing = self._soft_landing(t, q, dq, fault, sup)
            return landing[0].jets(t)

        step = SampleStep(self.estimator, self.controller, actuate, safety.check_rates,
                          recover=recover)
        step.reset(list(self.safety.last_q))
        deadline, policy, max_over = self.deadline, self.overrun, self.max_overruns
        compute, cycle = self.compute, self.cycle
        phase_index = {p: i for i, p in enumerate(PHASES)}
        i_soft = phase_index["soft_landing"]
        status_every = max(1, int(round(0.1 / rig.sample_time)))
        consecutive = 0
        t0 = None
        while True:
            t_rig, q = rig.read()
            c0 = perf()
            if t0 is None:
                t0 = t_rig
            t = t_rig - t0
            self._t = t
            self._last = (t, q)
            phase = plan.phase(t)
            if phase == "done" or (landing is not None and t >= landing[2]):
                return
            safety.check_measurement(q)
            yd = None if landing is None else landing[0].jets(t)
            s = step(t, q, yd)
            self._last_dq = dq = s.dq
            c1 = perf()
            dt_c = c1 - c0
            compute.append(dt_c)
            self._samples += 1
            overrun = None
            if dt_c > deadline:
                self._misses += 1
                consecutive += 1
                if policy == "stop" or consecutive > max_over:
                    rig.zero_outputs()      # first the motors, then the paperwork
                    overrun = (f"deadline overrun at t = {t:.3f} s: compute {dt_c * 1e3:.2f} ms "
                               f"> {deadline * 1e3:.2f} ms ({consecutive} in a row, policy "
                               f"{policy!r})")
            else:
                consecutive = 0
            if yd is None:
                ref = plan.evaluate(t, 0)
                r = (ref[0, 0], ref[1, 0])
            else:
                r = (yd[0][0], yd[1][0])
            V = (s.V_b, s.V_f)
            fault = None
            if sup is not None and landing is None and overrun is None:
                try:
                    sup.check(t, phase, q, r, s.limited, V)
                except SafetyFault as exc:
                    fault = exc
            if log is not None:
                log.write(_row(t, q, dq, r, (K_f * s.V_b, K_f * s.V_f), V, s.cmd, s.limited,
                               i_soft if landing is not None else phase_index[phase],
                               dt_c * 1e6, self._misses))
            if overrun is not None:
                raise SafetyFault("overrun", overrun)
            if fault is not None:
                if not fault.land:
                    raise fault
                landing = self._soft_landing(t, q, dq, fault, sup)
            if self.status is not None and self._samples % status_every == 0:
                self.status({"t": t, "phase": "soft_landing" if landing else phase,
                             "e1": q[0] - r[0], "e2": q[1] - r[1], "V_b": s.V_b,
                             "V_f": s.V_f, "deadline_misses": self._misses})
            cycle.append(perf() - c0)
