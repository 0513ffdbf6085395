"""The real-time loop: every sample read, check, estimate, control, limit, write, log.

One sample of :meth:`Loop.run`::

    t, q  = rig.read()                      # blocks on the sample clock
    safety.check_measurement(q)             # finite, no encoder jump, inside the envelope
    _, dq = estimator.update(q)             # velocities from angles
    safety.check_rates(dq)
    F     = controller.step(t, q, dq)       # thrusts (F_b, F_f), N
    V     = safety.limit(scale(t) * F / K_f)  # finite, limited, slew-limited volts
    rig.write(V)
    log.write(...)                          # every sample, flushed every few

The compute time (from the sample's arrival to the voltage written) is measured every sample
with ``time.perf_counter``; a sample whose compute time exceeds the ``deadline`` (default:
the sample time) is a deadline miss. The ``overrun`` policy decides what a miss does:
``"log"`` counts it and faults only after ``max_overruns`` consecutive misses (from the rig
file), ``"stop"`` faults at the first.

Whatever ends the run (the plan is done, a safety fault, an exception in the controller,
Ctrl-C), the loop writes 0 V at once, then stops the rig and closes the log with the status
and the reason.

Examples
--------
>>> import math
>>> from heli_lib.rig import connect
>>> class Hold:                       # a stand-in controller: constant thrust
...     def step(self, t, q, dq): return 0.0, 0.0
>>> class Plan:                       # a stand-in plan: 20 ms of sitting still
...     duration = 0.02
...     def evaluate(self, t, order=0): return np.zeros((2, 1))
...     def phase(self, t): return "flight" if t < self.duration else "done"
...     def output_scale(self, t): return 1.0
>>> rig = connect("sim", speedup=math.inf)
>>> result = Loop(rig, Hold(), Plan(), startup_samples=5).run()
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

from .plan import PHASES
from .safety import Safety, SafetyFault, startup_check

__all__ = ["Loop", "RunResult", "ScalarRates", "OVERRUN_POLICIES", "LOG_COLUMNS"]

OVERRUN_POLICIES = ("log", "stop")
#: Columns the loop adds to the run log after the standard ones. ``F_b``, ``F_f`` are the
#: thrusts applied (K_f times the limited voltages), ``F_*_cmd`` what the controller asked.
LOG_COLUMNS = ("F_b_cmd", "F_f_cmd", "phase", "compute_us", "deadline_misses")


class ScalarRates:
    """The loop's fast path of :class:`heli_lib.control.estimator.VelocityEstimator`.

    ``reset(q0)`` and ``update(q) -> rates`` on the estimator's float updater
    (:meth:`~heli_lib.control.estimator.VelocityEstimator.rate_updater`); the loop passes
    measured angles to the controller and needs the rates only.

    >>> from heli_lib.control.estimator import VelocityEstimator
    >>> ref, fast = VelocityEstimator(1e-3), ScalarRates(VelocityEstimator(1e-3))
    >>> ref.reset([0.0, 0.1, 0.0]); fast.reset([0.0, 0.1, 0.0])
    >>> for k in range(50):
    ...     q = [1e-3 * k, 0.1 - 2e-4 * k, 0.01 * math.sin(k)]
    ...     a, b = ref.update(q)[1], fast.update(q)
    >>> bool(np.allclose(a, b, rtol=0, atol=1e-12))
    True
    """

    def __init__(self, estimator):
        self.est = estimator
        self.reset(np.zeros(estimator.n))

    def reset(self, q0) -> None:
        self.est.reset(q0)
        self.update = self.est.rate_updater()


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


class Loop:
    """Runs a controller on a rig along a plan (see the module docstring).

    Parameters
    ----------
    rig : Rig
        A rig from :func:`heli_lib.rig.connect` (not yet started).
    controller : object
        ``step(t, q, dq) -> (F_b, F_f)`` in N; ``reset()`` is called when present.
    plan : FlightPlan or similar
        ``duration``, ``evaluate(t, order)``, ``phase(t)``, ``output_scale(t)``.
    safety : Safety, optional
        Default: from the rig's configuration.
    log : RunLog, optional
        Receives one row per sample (columns: the standard ones plus :data:`LOG_COLUMNS`).
    estimator : object, optional
        ``reset(q0)`` and ``update(q) -> (q_filtered, dq)`` (the controller gets the
        measured angles and the estimated rates); default
        :class:`heli_lib.control.estimator.VelocityEstimator` at the rig's sample time
        (stepped by :class:`ScalarRates`).
    K_f : float
        Thrust per motor volt, N/V (default from the rig's parameters or the defaults).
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

    def __init__(self, rig, controller, plan, safety: Safety | None = None, log=None,
                 estimator=None, K_f: float | None = None, overrun: str = "log",
                 deadline: float | None = None, status: Callable[[dict], None] | None = None,
                 startup_samples: int = 500, clock: Callable[[], float] = time.perf_counter):
        if overrun not in OVERRUN_POLICIES:
            raise ValueError(f"overrun policy must be one of {OVERRUN_POLICIES}, got {overrun!r}")
        self.rig, self.controller, self.plan, self.log = rig, controller, plan, log
        cfg = rig.config
        self.safety = safety or Safety(cfg, rig.sample_time)
        if estimator is None:
            from ..control.estimator import VelocityEstimator

            estimator = ScalarRates(VelocityEstimator(rig.sample_time))
        self.estimator = estimator
        if K_f is None:
            params = getattr(rig, "params", None)
            if params is None:
                from ..params import Parameters
                params = Parameters.default()
            K_f = params.actuator.K_f
        self.K_f = float(K_f)
        self.overrun = overrun
        self.deadline = float(deadline or rig.sample_time)
        self.max_overruns = cfg.safety.max_overruns
        self.status = status
        self.startup_samples = int(startup_samples)
        self.clock = clock
        self.compute: list[float] = []
        self.cycle: list[float] = []

    def run(self) -> RunResult:
        """Start the rig, fly the plan, and always end at 0 V with the rig stopped."""
        rig, log = self.rig, self.log
        self._misses = self._samples = 0
        self._t = 0.0
        self._last = None
        self._traceback = ""
        self._last_dq = (math.nan, math.nan, math.nan)
        status, reason, kind, startup = "complete", "plan finished", "", {}
        try:
            rig.start()
            self.safety.reset()
            startup = startup_check(rig, self.safety, self.startup_samples)
            rig.enable_motors()          # the amplifier only after the check at 0 V
            if hasattr(self.controller, "reset"):
                self.controller.reset()
            if hasattr(self.estimator, "reset"):
                self.estimator.reset(np.array(self.safety.last_q))
            self._fly()
        except SafetyFault as exc:
            rig.zero_outputs()
            status, reason, kind = "fault", exc.reason, exc.kind
        except KeyboardInterrupt:
            rig.zero_outputs()
            status, kind = "interrupted", "interrupt"
            reason = "interrupted by the operator (Ctrl-C)"
        except Exception as exc:  # noqa: BLE001 - any failure must end at 0 V, then be reported
            rig.zero_outputs()
            status, reason, kind = "error", f"{type(exc).__name__}: {exc}", "exception"
            self._traceback = traceback.format_exc()
        finally:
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
                dq = self._last_dq
                try:
                    ref = self.plan.evaluate(t, 0)[:, 0]
                except Exception:  # noqa: BLE001 - the row is written whatever the plan does
                    ref = (math.nan, math.nan)
                log.write((t, q[0], q[1], q[2], dq[0], dq[1], dq[2], ref[0], ref[1],
                           0.0, 0.0, 0.0, 0.0, math.nan, math.nan, PHASES.index("done"),
                           math.nan, self._misses))
            log.close(status, result=result.to_dict(), rig=rig.info())
        return result

    def _fly(self):
        rig, safety, est, ctrl, plan, log = (self.rig, self.safety, self.estimator,
                                             self.controller, self.plan, self.log)
        perf = self.clock
        if isinstance(est, ScalarRates):
            est_update = est.update
        else:
            upd = est.update

            def est_update(q):
                return upd(q)[1]
        K_f = self.K_f
        inv_kf = 1.0 / K_f
        deadline, policy, max_over = self.deadline, self.overrun, self.max_overruns
        compute, cycle = self.compute, self.cycle
        phase_index = {p: i for i, p in enumerate(PHASES)}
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
            if phase == "done":
                return
            safety.check_measurement(q)
            dq = est_update(q)
            self._last_dq = dq
            safety.check_rates(dq)
            F_b, F_f = ctrl.step(t, q, dq)
            s = plan.output_scale(t) * inv_kf
            v_b, v_f = safety.limit(s * F_b, s * F_f)
            rig.write(v_b, v_f)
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
            ref = plan.evaluate(t, 0)
            if log is not None:
                log.write((t, q[0], q[1], q[2], dq[0], dq[1], dq[2], ref[0, 0], ref[1, 0],
                           K_f * v_b, K_f * v_f, v_b, v_f, F_b, F_f, phase_index[phase],
                           dt_c * 1e6, self._misses))
            if overrun is not None:
                raise SafetyFault("overrun", overrun)
            if self.status is not None and self._samples % status_every == 0:
                self.status({"t": t, "phase": phase, "e1": q[0] - ref[0, 0],
                             "e2": q[1] - ref[1, 0], "V_b": v_b, "V_f": v_f,
                             "deadline_misses": self._misses})
            cycle.append(perf() - c0)
