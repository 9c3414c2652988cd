"""rotlib: rotations in 3D (being written)."""
