"""Independent references the simulation is checked against: the closed form, sympy, and the verification run."""
