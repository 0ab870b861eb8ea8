"""Data only: MJCF files and TOML parameter tables, read through `auvdock.sim.scenario`."""
