"""Layer 1, the terramechanics core: parameters, soil relations, the steady-state turn
solver, kinematics and the catalogue (numpy, scipy, numba and PyYAML only; never
Gymnasium, matplotlib, torch or the agents)."""
