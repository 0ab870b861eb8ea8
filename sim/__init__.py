"""MuJoCo world, hydrodynamics, actuators, the SITL loop, recording and the CLI."""
