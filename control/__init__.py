"""Traveling waypoint, sliding-mode controller and thrust allocation (numpy, and numba for the per-tick kernels: jit.py)."""
