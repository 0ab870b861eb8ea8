"""Output files: checked before any work, written whole or not at all, with the usual
permissions, and (for default names) never over another run's file.

- `check_writable(option, path)` refuses, before any work, a path that cannot be written:
  a folder, a non-regular file (a device such as /dev/null would be replaced by the
  rename), a parent that is a file, a name too long for the file system, or a folder
  where a file cannot be created. The last is tried, not guessed: `os.access` says yes
  to root on a read-only folder, a probe file does not lie.
- `atomic_path(path)` yields a temporary name beside `path` and renames it onto `path`
  when the block ends without an error (removing it otherwise): a path holds a whole file
  or what it held before. The temporary file is created with mode 0666 masked by the
  umask (0644 under the usual 022), as `open()` would; `tempfile.mkstemp` gives 0600.
- `reserve(path)` creates `path` exclusively (or `stem_2.suffix`, `stem_3.suffix`, ...):
  two runs started in the same second get two names; `atomic_path` later replaces the
  empty placeholder with the whole file.
"""

from __future__ import annotations

import contextlib
import json
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

from .errors import OptionError

_TMP_EXTRA = len(".") + len(".12345678.tmp")  # what the temporary name adds to a file name


def _existing_ancestor(path: Path) -> Path:
    parent = path.parent
    while not os.path.lexists(parent) and parent != parent.parent:
        parent = parent.parent
    return parent


def _create(path: Path) -> None:
    """Create an empty file exclusively, mode 0666 & ~umask."""
    os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))


def check_writable(option: str, path: str | Path | None) -> None:
    """Refuse an output that cannot be written (OptionError naming the option), before any work."""
    if path is None:
        return
    path = Path(path)
    if path.is_dir():
        raise OptionError(option, f"cannot write {path}: it is a folder")
    if os.path.lexists(path) and not path.is_file():
        raise OptionError(option, f"cannot write {path}: it exists and is not a regular file")
    parent = _existing_ancestor(path)
    if not parent.is_dir():
        raise OptionError(option, f"cannot write {path}: {parent} is not a folder")
    try:
        name_max = os.pathconf(parent, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    if len(os.fsencode(path.name)) + _TMP_EXTRA > name_max:
        raise OptionError(option, f"cannot write {path}: the file name is longer than this file system allows")
    probe = parent / f".auvdock-probe-{uuid.uuid4().hex[:8]}"
    try:
        _create(probe)
        probe.unlink()
    except OSError as err:
        raise OptionError(option, f"cannot write {path}: {err.strerror or err} in {parent}") from None


def not_the_scenario(scenario, *outputs: tuple[str, str | Path | None]) -> None:
    """Refuse an output option that names the scenario file being read (it would be lost)."""
    for option, path in outputs:
        if path is not None and scenario is not None and Path(path).resolve() == Path(scenario).resolve():
            raise OptionError(option, f"{path} is the scenario file itself: writing there would destroy it")


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside `path`, renamed onto it when the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.tmp")
    _create(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | Path, obj) -> None:
    """Write JSON through a temporary file and a rename: never a half-written file."""
    with atomic_path(path) as tmp, open(tmp, "w") as f:
        json.dump(obj, f)


def reserve(path: str | Path, option: str = "--rrd") -> Path:
    """Create `path`, or the first free `stem_K.suffix`, exclusively and empty; returns it."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        for k in range(1, 1000):
            name = path if k == 1 else path.with_name(f"{path.stem}_{k}{path.suffix}")
            try:
                _create(name)
                return name
            except FileExistsError:
                continue
    except OSError as err:
        raise OptionError(option, f"cannot write the default {path}: {err.strerror or err}; give --rrd PATH or --no-record") from None
    raise OptionError(option, f"999 files named like {path} exist already; give --rrd PATH")
