"""The model: parameters, spring and damping torques, the :class:`Arm` on Pinocchio, energies, statics,
linearisation."""
