"""A stand-in for Quanser's ``quanser`` Python package (tests only).

Only ``quanser.hardware`` is provided; it mimics the HIL API of the Quanser SDK and drives a
simulated helicopter instead of a board. Tests put ``tests/fake_quanser`` on ``sys.path``.
"""
