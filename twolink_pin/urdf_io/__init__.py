"""URDF in and out: reading (with meshes), writing, the shipped URDFs, and :func:`load_arm`."""
