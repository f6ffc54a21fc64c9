"""Simulation: one motion, MATLAB's ode45, the time-step check, trajectories and their files,
batches, compiled kernels."""
