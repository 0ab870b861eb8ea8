"""Traveling waypoint, sliding-mode controller and thrust allocation (numpy only)."""
