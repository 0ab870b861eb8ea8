"""`auvdock replay PATH`: a recording opened in the Rerun viewer, or one line saying why
not (not a recording, no viewer installed, no display) and how to view it elsewhere."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from .errors import AuvdockError, OptionError
from .terminal import CALLER_ENV


def cmd_replay(args) -> int:
    from .recording import MAGIC

    path = Path(args.path)
    if path.is_dir():
        raise OptionError(str(path), "is a folder, not a recording")
    if not path.is_file():
        raise OptionError(str(path), "no such recording")
    try:
        with path.open("rb") as f:
            head = f.read(len(MAGIC))
    except OSError as err:
        raise OptionError(str(path), f"cannot read it: {err.strerror or err}") from None
    if head != MAGIC:
        raise OptionError(str(path), "not a Rerun recording (an .rrd file begins with the bytes RRF)")
    viewer = shutil.which("rerun")
    if viewer is None:
        raise AuvdockError(f"the Rerun viewer is not installed; `pip install rerun-sdk`, then `rerun {path}`")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and sys.platform.startswith("linux"):
        raise AuvdockError(
            f"no display here; copy {path} to a machine with one and run `rerun {path}` "
            f"(or `rerun --serve-web {path}` here and open the printed address in a browser)"
        )
    env = dict(os.environ)
    if env.get("RUST_LOG") == "off" and "RUST_LOG" not in CALLER_ENV:
        del env["RUST_LOG"]  # the viewer's own log is the user's to see
    code = subprocess.call([viewer, "--", str(path)], env=env)  # `--`: a file named like an option is still a file
    if code != 0:
        why = f"was stopped by signal {-code}" if code < 0 else f"exited with status {code}"
        raise AuvdockError(f"the Rerun viewer {why} (its own messages are above)")
    return 0
