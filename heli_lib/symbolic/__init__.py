"""Build time: everything that needs SymPy, and the one writer of ``heli_lib/generated``.

Derivation: :mod:`.model` (twists, D(q), Christoffel symbols, forces), :mod:`.trig`,
:mod:`.lumped`, :mod:`.simplified` (the simplified model (27)), :mod:`.jets` (reference
jets and the total time derivative), :mod:`.flat` (flat parametrization), :mod:`.controller`
(the laws (28)-(32)).

Code generation: :mod:`.codegen` (``python -m heli_lib.symbolic.codegen`` writes every file
of ``heli_lib/generated``) runs the generators :mod:`.model_codegen`,
:mod:`.controller_codegen` and :mod:`.plant_codegen`, which only return sources.

The run-time packages (:mod:`heli_lib.model`, :mod:`heli_lib.control`, :mod:`heli_lib.sim`,
:mod:`heli_lib.rig`) import none of these modules; they use the generated code.
"""
