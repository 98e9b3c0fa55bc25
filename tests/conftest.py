"""Shared test setup for every layer's tests (tests/physics, design, envs, agents).

matplotlib draws off-screen (Agg) in every test: set here, before any test module
imports pyplot. ``tests/physics/reference_model.py``, the independent model the solver
is checked against, is importable as ``reference_model`` through ``pythonpath`` in
pyproject.toml.
"""

import matplotlib

matplotlib.use("Agg")
