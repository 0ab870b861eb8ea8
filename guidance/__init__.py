"""Trajectory generators (Sec. 3-4 of the paper): numpy/scipy only, never MuJoCo."""
