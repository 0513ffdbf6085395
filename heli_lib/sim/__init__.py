"""The simulator: full and simplified plants, stick-slip friction, encoders, the sampled
closed loop, the paper's scenarios and a batched Monte-Carlo mode.

- :mod:`.friction`: stick-slip joint friction and an event-located reference integrator.
- :mod:`.plant`: :class:`~.plant.FullPlant` (full model, original forces (20)) and
  :class:`~.plant.SimplifiedPlant` (model (27)), their actuator (``F = K_f V``) and end stops.
- :mod:`.sensors`: quantizing (and optionally noisy) encoders.
- :mod:`.closed_loop`: controller sampled at 1 ms with zero-order hold.
- :mod:`.scenarios`: the travel and elevation manoeuvres from steady hover.
- :mod:`.batched`: many parameter-perturbed runs at once on numpy arrays.

The compiled engine :mod:`heli_lib.fast` runs the same closed loop and batch (the default
of scenarios, ``heli sim`` and :func:`~.batched.simulate_batch`); this package is the
readable reference it is tested against.

Nothing here imports SymPy: the fast plant code is written at build time by
:mod:`heli_lib.symbolic.plant_codegen`.
"""
