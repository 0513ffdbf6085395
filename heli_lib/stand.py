"""The stand of Quanser's 3-DOF helicopter: where its mechanical stops are.

The one place of these two numbers: the simulator's plant (:class:`heli_lib.sim.plant.EndStops`),
the rig file's optional ``[stand]`` table (:class:`heli_lib.rig.config.StandConfig`) and the
feasibility check's pitch limit (:data:`heli_lib.control.feasibility.PITCH_LIMIT_DEG`) take
them from here.
"""

#: The elevation travels this far from the table (the rest elevation) up to its upper stop.
ELEVATION_RANGE_DEG = 63.5
#: The pitch is stopped at plus or minus this.
PITCH_STOP_DEG = 32.0
