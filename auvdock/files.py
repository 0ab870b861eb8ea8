"""Output files: checked before any work, written whole or not at all, never through a
symbolic link, with the usual permissions, and (for default names) never over another
run's file. Every file a command writes goes through this module.

- `check_writable(option, path)` refuses, before any work, a path that cannot be written:
  a symbolic link (a link is never written through, even one pointing at a regular file),
  a folder, a non-regular file (a device such as /dev/null would be replaced by the
  rename), a parent that is a file, a name that is not valid UTF-8 (Rerun cannot open
  it, and a result names its files), a name too long for the file system, or a folder
  where a file cannot be created. The last is tried, not guessed: `os.access` says yes
  to root on a read-only folder, a probe file does not lie.
- `atomic_path(path)` yields a temporary name beside `path` (created exclusively, so never
  a link) and renames it onto `path` when the block ends without an error (removing it
  otherwise): a path holds a whole file or what it held before. A link found at `path`
  is refused (`rename` would replace the link, not write through it, but a link where a
  result goes is someone else's file). The temporary file has mode 0666 masked by the
  umask (0644 under the usual 022), as `open()` would; `tempfile.mkstemp` gives 0600.
- `append_line(path, text)` appends one line to a file opened with O_NOFOLLOW (a link is
  refused, not followed), flushed and fsynced.
- `subfolder(parent, name)` creates (or finds) a real folder `parent/name`, never a link.
- `reserve(path)` creates `path` exclusively (or `stem_2.suffix`, `stem_3.suffix`, ...):
  two runs started in the same second get two names; `atomic_path` later replaces the
  empty placeholder with the whole file.
- `check_folder(option, folder, files, folders, held)`: a command's output folder, before
  any work: each of its `files` writable (`check_writable`: not a folder, not a link, ...),
  each of its `folders` a real folder if present, and, unless it holds the command's own
  output to resume (`held`), nothing in it: a new output goes into a new or empty folder
  (a lock file or a temporary file this module left when a process was killed aside), so
  a command never writes among files it did not make.
- A single-file output (`plan --out`, `run --json`, `--rrd`, `compare --out`) that names an
  existing regular file replaces it, as `-o` does in any tool: the user named it. It is
  refused only inside a folder a command keeps as its own output (`check_writable` through
  `_owned_folder`): a campaign's, a benchmark's or a reproduction's folder, or any folder
  below one (a campaign's rrd/, a benchmark's campaigns/), recognised by its record
  (`command_record`: a campaign.json, benchmark.json or report.json that is the JSON object
  that command writes, not merely a file of that name: report.json and the like are
  everyone's names), so no command replaces a file of another command's output.
- `enclosing_output(out)`: the command's output folder a new output folder would lie
  inside, but where that command puts its own (NESTED: a benchmark's
  campaigns/PLANNER/CONDITION, a reproduction's montecarlo-*): refused by the commands
  that make folders (campaign/store.py `check_not_in_a_campaign`).
A write that fails (a full disk, `ulimit -f`) raises an OSError naming the file it was
writing (not its temporary name), which the command line prints on one line.
"""

from __future__ import annotations

import contextlib
import errno
import fnmatch
import json
import os
import re
import stat
import uuid
from collections.abc import Callable, Collection, Iterator
from pathlib import Path

from .errors import OptionError

_TMP_EXTRA = len(".") + len(".12345678.tmp")  # what the temporary name adds to a file name
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
LINK_REFUSED = "is a symbolic link: a result is never written through one"


def _existing_ancestor(path: Path) -> Path:
    parent = path.parent
    while not os.path.lexists(parent) and parent != parent.parent:
        parent = parent.parent
    return parent


def _create(path: Path) -> None:
    """Create an empty file exclusively (so never through a link), mode 0666 & ~umask."""
    os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC, 0o666))


def _not_utf8(path: Path) -> bool:
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


# the record each command keeps in its output folder, and what makes a JSON object that record
OUTPUT_RECORDS: dict[str, Callable[[dict], bool]] = {
    "campaign.json": lambda r: {"scenario_sha256", "set", "trials", "seed"} <= r.keys(),  # Campaign.identity
    "benchmark.json": lambda r: {"suite_version", "suite", "seeds"} <= r.keys(),  # Benchmark.identity
    "report.json": lambda r: str(r.get("command", "")).startswith("auvdock reproduce ") and isinstance(r.get("sizes"), dict) and "seed" in r,
}
_RECORD_BYTES = 1 << 22  # a record is a few kB (a whole report's tables some 100 kB): a larger file is someone else's


def command_record(folder: str | Path, name: str) -> dict | None:
    """`folder/name` (one of OUTPUT_RECORDS) when it is the record that command writes: a
    regular file holding a JSON object with that command's keys; else None (missing, a
    folder or a FIFO, not JSON, another program's file of the same name)."""
    path = Path(folder) / name
    try:
        if not path.is_file():
            return None
        with open(path, "rb") as f:
            data = f.read(_RECORD_BYTES + 1)
        record = json.loads(data) if len(data) <= _RECORD_BYTES else None
    except (OSError, ValueError, RecursionError):
        return None
    return record if isinstance(record, dict) and OUTPUT_RECORDS[name](record) else None


def output_record(folder: str | Path) -> str | None:
    """The name of the command record `folder` holds (`command_record`), if any."""
    return next((name for name in OUTPUT_RECORDS if command_record(folder, name) is not None), None)


# where a command puts its own output folders inside another's: a benchmark's campaigns, a reproduction's
NESTED = {"benchmark.json": ("campaigns", "*", "*"), "report.json": ("montecarlo-*",)}


def enclosing_output(out: str | Path) -> tuple[Path, str] | None:
    """The command's output folder (`output_record`) that the output folder `out` lies
    inside, and its record's name; None where there is none, where `out` is a place that
    command puts its own (NESTED: a benchmark's campaigns/PLANNER/CONDITION), or where `out`
    holds a record of its own already (it is resumed where it is)."""
    real = Path(os.path.realpath(out))
    if output_record(real) is not None:
        return None
    for folder in real.parents:
        record = output_record(folder)
        if record is None:
            continue
        parts, pattern = real.relative_to(folder).parts, NESTED.get(record, ())
        if len(parts) != len(pattern) or not all(fnmatch.fnmatchcase(a, b) for a, b in zip(parts, pattern, strict=True)):
            return folder, record
    return None


def _owned_folder(path: Path) -> tuple[Path, str] | None:
    """The nearest folder above `path` that holds a command's output record, and the record's name."""
    real = Path(os.path.realpath(path))
    return next(((folder, name) for folder in real.parents if (name := output_record(folder)) is not None), None)


def check_writable(option: str, path: str | Path | None, in_output_folder: bool = False) -> None:
    """Refuse an output that cannot be written (OptionError naming the option), before any
    work. A single file (`in_output_folder` False) is also refused inside another command's
    output folder (`_owned_folder`); a command's own folder files pass True."""
    if path is None:
        return
    if str(path) == "":
        raise OptionError(option, "needs a file name, got ''")
    if str(path).endswith(("/", os.sep)):
        raise OptionError(option, f"cannot write {path}: the name ends in a slash (a folder's)")
    path = Path(path)
    if _not_utf8(path):
        raise OptionError(option, f"cannot write {str(os.fsencode(path))[1:]}: the name is not valid UTF-8")
    if path.is_symlink():
        raise OptionError(option, f"cannot write {path}: it {LINK_REFUSED}")
    if path.is_dir():
        raise OptionError(option, f"cannot write {path}: it is a folder")
    if os.path.lexists(path) and not path.is_file():
        raise OptionError(option, f"cannot write {path}: it exists and is not a regular file")
    owned = None if in_output_folder else _owned_folder(path)
    if owned is not None:
        owner, record = owned
        raise OptionError(option, f"cannot write {path}: {owner} is a command's output folder ({record}); its files are that command's own: write elsewhere")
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


def _leftover(name: str, own: Collection[str]) -> bool:
    """A temporary left by a process killed mid-write: a probe (`.auvdock-probe-*`),
    reproduce's staging folder (`.auvdock-reproduce-*`), or `atomic_path`'s
    `.NAME.12345678.tmp` of one of the `own` names."""
    if name.startswith((".auvdock-probe-", ".auvdock-reproduce-")):
        return True
    match = re.fullmatch(r"\.(.+)\.[0-9a-f]{8}\.tmp", name)
    return match is not None and match.group(1) in own


def check_folder(option: str, folder: Path, files: Collection[str], folders: Collection[str], held: bool, lock: str | None = None) -> None:
    """Refuse (OptionError naming the option) an output folder a command cannot or must
    not write (the module docstring). `held`: the folder holds the command's own output,
    to be resumed (its other files are left alone); `lock`: the name of the command's lock
    file, which a killed run leaves in a folder that holds nothing else."""
    for name in files:
        check_writable(option, folder / name, in_output_folder=True)
    for name in folders:
        path = folder / name
        if path.is_symlink():
            raise OptionError(option, f"cannot write in {path}: it {LINK_REFUSED}")
        if os.path.lexists(path) and not path.is_dir():
            raise OptionError(option, f"cannot write in {path}: it exists and is not a folder")
    if held:
        return
    try:
        names = sorted(os.listdir(folder))
    except FileNotFoundError:
        return
    own = {*files, *folders, *([lock] if lock else [])}
    foreign = sorted((n for n in names if n != lock and not _leftover(n, own)), key=lambda n: (n.startswith("."), n))  # a hidden file named last
    if foreign:
        more = f" and {len(foreign) - 1} more" if len(foreign) > 1 else ""
        why = f"holds files this command did not make ({foreign[0]}{more}): give a new or empty folder; nothing there is overwritten"
        raise OptionError(option, f"{folder} {why}")


def not_the_scenario(scenario, *outputs: tuple[str, str | Path | None]) -> None:
    """Refuse an output option that names the scenario file being read (it would be lost)."""
    for option, path in outputs:
        if path is not None and scenario is not None and Path(path).resolve() == Path(scenario).resolve():
            raise OptionError(option, f"{path} is the scenario file itself: writing there would destroy it")


def refuse_link(path: str | Path) -> None:
    """An OSError (ELOOP) naming `path` when it is a symbolic link."""
    if os.path.islink(path):
        raise OSError(errno.ELOOP, LINK_REFUSED, str(path))


@contextlib.contextmanager
def naming(path: str | Path, *aliases: str | Path) -> Iterator[None]:
    """An OSError inside the block that names no file (a write's ENOSPC, EFBIG) or one of
    `aliases` (a temporary name) is raised again naming `path`."""
    try:
        yield
    except OSError as err:
        if err.filename is None or str(err.filename) in {str(a) for a in aliases}:
            raise OSError(err.errno, err.strerror or str(err), str(path)) from err
        raise


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside `path`, renamed onto it when the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    refuse_link(path)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.tmp")
    with naming(path, tmp):
        _create(tmp)
    try:
        with naming(path, tmp):
            yield tmp
            refuse_link(path)
            os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str | bytes) -> None:
    """Write text (or bytes) through a temporary file and a rename: never a half-written file."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(text.encode() if isinstance(text, str) else text)


def write_json_atomic(path: str | Path, obj, indent: int | None = None) -> None:
    """Write JSON through a temporary file and a rename: never a half-written file."""
    write_text_atomic(path, json.dumps(obj, indent=indent))


def append_line(path: str | Path, text: str) -> None:
    """Append `text` and a newline to `path` (created if missing, never through a link),
    flushed and fsynced before it returns."""
    with naming(path):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | _NOFOLLOW | _CLOEXEC, 0o666)
        except OSError as err:
            if err.errno == errno.ELOOP:
                raise OSError(errno.ELOOP, LINK_REFUSED, str(path)) from None
            raise
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise OSError(errno.EINVAL, "is not a regular file", str(path))
            data = (text + "\n").encode()
            while data:
                data = data[os.write(fd, data) :]
            os.fsync(fd)
        finally:
            os.close(fd)


def subfolder(parent: str | Path, name: str) -> Path:
    """`parent/name`, created if missing; refused (OSError naming it) when it is a link or
    not a folder, so nothing written in it lands outside `parent`."""
    path = Path(parent) / name
    with contextlib.suppress(FileExistsError):
        os.mkdir(path)
    refuse_link(path)
    if not stat.S_ISDIR(os.lstat(path).st_mode):
        raise OSError(errno.ENOTDIR, "is not a folder", str(path))
    return path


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


def write_result(path, obj) -> OSError | None:
    """Write a result file before anything is printed; a fault (a full disk) is returned,
    to be raised after the output: the printed table is then the only copy of the result."""
    try:
        write_json_atomic(path, obj)
    except OSError as err:
        return OSError(err.errno, f"{err.strerror or err}; the result is printed above", err.filename)
    return None
