"""AUV docking software-in-the-loop simulator: `auvdock.guidance`, `auvdock.control`, `auvdock.sim`.

The three top-level folders of the repository are shipped under this one namespace (see
pyproject.toml's package-dir mapping), so they never shadow python-control's `control`
or any other installed `sim`/`guidance` package.
"""

__version__ = "0.1.0"
