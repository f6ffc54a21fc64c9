"""URDF in and out: reading (with meshes), writing, and :func:`load_arm`."""
