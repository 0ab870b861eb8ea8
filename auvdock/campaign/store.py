"""The campaign's folder, the one place a campaign's files are written and read:
campaign.json (the campaign's identity), scenarios/trial_NNNN.toml (each trial that
changes the scenario, written before any trial runs), trials.jsonl and paths.jsonl (one
line a finished trial, flushed and fsynced), rrd/trial_NNNN.rrd (with `record`).

Results, never lost: a row in trials.jsonl means its trial is done; resuming skips the
trials already there, failed ones included (delete a line to run its trial again).

What a campaign may do with a folder (`Existing`): REFUSE one that holds a campaign
(a fresh start only), RESUME the same campaign (and refuse an empty folder), or
RESUME_OR_START (the same campaign is resumed, an empty or absent folder started). A
folder that holds another campaign is always refused, never replaced: a campaign
removes and overwrites nothing but its own files.

Hostile folders (docs/cli.md): every file and sub-folder the campaign writes is written
through auvdock/files.py, never through a symbolic link (a link among the campaign's own
names is refused before any work); the folder is locked (an exclusive `flock` on
DIR/.auvdock.lock, held until `close`) so two campaigns never write one folder; the
campaign is the same when its scenario's content is (not its spelling: `./s.toml` resumes
`s.toml`); and every line read back on resume is checked (JSON, a row's schema, a trial
of this campaign, none twice) or refused naming the file and the line (exit 2).
"""

from __future__ import annotations

import contextlib
import enum
import errno
import fcntl
import json
import math
import os
from pathlib import Path

from ..errors import FieldError, InputError, OptionError
from ..files import append_line, check_folder, command_record, enclosing_output, subfolder, write_text_atomic
from .draws import Campaign, Trial, draw_trials
from .envelope import FILES as ENVELOPE_FILES
from .report import FIGURES
from .trial import RESULT_COLUMNS

LOCK = ".auvdock.lock"
RECORDS = ("campaign.json", "trials.jsonl", "paths.jsonl")  # any one of them: the folder holds a campaign
OWN_FILES = (*RECORDS, "summary.json", "trials.parquet", "campaign.rrd", *FIGURES, *ENVELOPE_FILES)
OWN_FOLDERS = ("scenarios", "rrd")
OWN = (*OWN_FILES, *OWN_FOLDERS, LOCK)  # every name a campaign writes in its folder
_TEXT_COLUMNS = ("error", "ended", "message", "outcome")  # outcome: the terminal phase's (sim/terminal.py), None without one
PATH_FORM = '{"trial": k, "xyz": [[x, y, z], ...]}'
_STATUSES = ("ok", "failed")


class Existing(enum.Enum):
    REFUSE = "refuse"
    RESUME = "resume"
    RESUME_OR_START = "resume-or-start"


def _lines(path: Path):
    """(line number, JSON value) of every complete line (the last without its newline is
    complete when it is a JSON object, as an editor may leave it; else a crash cut it short
    and it is skipped); InputError naming the file and line for one that is not JSON."""
    if not path.exists():
        return
    for n, line in enumerate(_complete(path.read_bytes()).splitlines(), 1):
        if not line.strip():
            continue
        try:
            yield n, json.loads(line)
        except (ValueError, RecursionError):
            raise InputError(str(path), f"line {n}", "not JSON: delete or repair the line") from None


def _complete(data: bytes) -> bytes:
    """A records file's complete lines: a last line without its newline ended with one
    when it is a whole JSON object (a row or a path, as an editor may leave it), else cut
    (a crash cut it short: an object cut short of its closing brace never parses)."""
    if not data or data.endswith(b"\n"):
        return data
    cut = data.rfind(b"\n") + 1
    try:
        whole = data[cut:].strip() != b"" and isinstance(json.loads(data[cut:]), dict)
    except (ValueError, RecursionError):
        whole = False
    return data + b"\n" if whole else data[:cut]


def read_jsonl(path: Path) -> list[dict]:
    """The complete lines of a JSON-lines file, each a JSON value."""
    return [value for _, value in _lines(path)]


def _number(value) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value))


def row_problem(row, trial: Trial | None) -> str | None:
    """Why `row` is not a row of `trial` (None when it is one): trials.jsonl's schema."""
    if not isinstance(row, dict):
        return f"not a trial's row (a JSON object), got {type(row).__name__}"
    if trial is None:
        return f"trial {row.get('trial')!r} is not one of this campaign's"
    want = {k: v for k, v in trial.columns().items() if k in ("trial", "set", "index", "seed")}
    got = {k: row.get(k) for k in want}
    if got != want:
        return f"{got} is not this campaign's trial {trial.trial} ({want})"
    missing = [k for k in RESULT_COLUMNS if k not in row]
    if missing:
        return f"no {', '.join(missing[:3])}{'...' if len(missing) > 3 else ''}: not a trial's row"
    if row["status"] not in _STATUSES or not isinstance(row["docked"], bool):
        return f"status {row['status']!r} / docked {row['docked']!r}: not a trial's row"
    for key in RESULT_COLUMNS:
        ok = (
            isinstance(row[key], str) or row[key] is None
            if key in _TEXT_COLUMNS
            else key in ("status", "docked") or (isinstance(row[key], bool) and key == "captured") or _number(row[key])
        )
        if not ok:
            return f"{key} = {str(row[key])[:40]!r}: not a trial's value"
    return None


def holds_campaign(out: Path) -> bool:
    return any(os.path.lexists(out / name) for name in RECORDS)


class Store:
    """The campaign's directory (see the module docstring). `trials`: the campaign's
    trials (drawn here when not given), against which rows read back are checked.
    The folder is created and stays locked until `close()` (or the end of a `with`
    block); `lock=False` checks the folder only (and creates nothing)."""

    def __init__(self, campaign: Campaign, existing: Existing = Existing.REFUSE, trials: list[Trial] | None = None, lock: bool = True):
        self.c, self.out = campaign, campaign.out
        self.rows_file, self.paths_file = self.out / "trials.jsonl", self.out / "paths.jsonl"
        self._lock: FolderLock | None = None
        if existing is Existing.RESUME and not holds_campaign(self.out):  # said before what else the folder holds
            raise FieldError("campaign", "resume", f"{self.out} holds no campaign (no campaign.json): nothing to resume or report")
        check_campaign_folder(self.out)
        if lock:  # lock=False: a check only, before any work (nothing is created)
            self._lock = FolderLock(self.out, "campaign")
        try:
            self.resumed = self._check(existing)
            self.trials = {t.trial: t for t in (trials if trials is not None else draw_trials(campaign))}
            self.rows = self._read_rows() if self.resumed else []
        except BaseException:
            self.close()
            raise

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    def close(self) -> None:
        """Release the folder's lock (FolderLock.release: its file and the folder go only
        if made here and nothing was begun: a refusal, a Ctrl-C before the cluster was up)."""
        if self._lock is not None:
            self._lock.release(self.begun)
            self._lock = None

    def _check(self, existing: Existing) -> bool:
        """Whether the folder holds this campaign to resume; refuses what the mode forbids."""
        meta = self.out / "campaign.json"
        if not holds_campaign(self.out):
            if existing is Existing.RESUME:
                raise FieldError("campaign", "resume", f"{self.out} holds no campaign (no campaign.json): nothing to resume or report")
            return False
        if existing is Existing.REFUSE:
            raise FieldError("campaign", "out", f"{self.out} already holds a campaign: resume it, or choose another folder")
        if not meta.exists():
            raise FieldError("campaign", "out", f"{self.out} holds campaign files but no campaign.json: not a campaign to resume; choose another folder")
        try:
            old = json.loads(meta.read_text())
        except (ValueError, OSError, RecursionError) as err:
            raise FieldError("campaign", "resume", f"{meta} is not a campaign's record ({type(err).__name__}); start again in another folder") from None
        if not isinstance(old, dict):
            raise FieldError("campaign", "resume", f"{meta} is not a campaign's record (a JSON {type(old).__name__}); start again in another folder")
        for key, value in self.c.identity().items():
            if key == "scenario":  # its spelling: the campaign is its content's (scenario_sha256)
                continue
            was = old.get(key, "idvd" if key == "method" else None)  # an IDVD campaign's record names no method
            if was != value:
                said = f"{was!r} (the default)" if key == "method" and "method" not in old else repr(was)
                raise FieldError("campaign", "out", f"{self.out} holds another campaign ({key} {said}, not {value!r}); choose another folder")
        return True

    def _read_rows(self) -> list[dict]:
        """trials.jsonl's rows, each checked (row_problem), none twice; paths.jsonl's lines too."""
        rows: dict[int, dict] = {}
        for n, row in _lines(self.rows_file):
            key = row.get("trial") if isinstance(row, dict) else None
            trial = self.trials.get(key) if isinstance(key, int) and not isinstance(key, bool) else None
            why: str | None
            if isinstance(row, dict) and trial is None:
                why = f"trial {repr(key)[:40]} is not one of this campaign's 0 to {len(self.trials) - 1}"
            else:
                why = row_problem(row, trial)
            if why is None and key in rows:
                why = f"trial {key} is there twice (first on an earlier line)"
            if why:
                raise InputError(str(self.rows_file), f"line {n}", f"{why}; delete the line to run its trial again")
            assert trial is not None  # a row of no trial has a why
            rows[trial.trial] = row
        self.paths()  # checked now, before any work
        return list(rows.values())

    def begin(self, trials: list[Trial], mend: bool = True) -> None:
        """Write campaign.json and the trials' scenario files; with `mend` (trials are to be
        appended), end a whole last line with its newline and cut one a crash left
        half-written (a report alone leaves the records as they are)."""
        folder = subfolder(self.out, "scenarios")
        write_text_atomic(self.out / "campaign.json", json.dumps(self.c.identity(), indent=1))
        for t in trials:
            if t.changes_scenario:
                write_text_atomic(folder / f"{t.file}.toml", t.scenario_text())
        for path in (self.rows_file, self.paths_file) if mend else ():
            if path.exists():
                data = path.read_bytes()
                complete = _complete(data)
                if complete != data:
                    write_text_atomic(path, complete)

    @property
    def begun(self) -> bool:
        return (self.out / "campaign.json").exists()

    def append(self, trial: Trial, row: dict, extras: dict) -> None:
        """Path, recording, then the row: a row in trials.jsonl means the trial is done."""
        if "rrd" in extras:
            rrd = subfolder(self.out, "rrd") / f"{trial.file}.rrd"
            write_text_atomic(rrd, extras["rrd"])
            row["rrd"] = str(rrd)
        if "path" in extras:
            append_line(self.paths_file, json.dumps({"trial": trial.trial, "xyz": extras["path"]}, allow_nan=False))
        append_line(self.rows_file, json.dumps(row, allow_nan=False))
        self.rows.append(row)

    def reread(self) -> None:
        """The rows as trials.jsonl holds them, after a Ctrl-C: it may come between a row's
        line and its entry in `rows` (while the line is fsynced), and the line is what makes
        a trial done."""
        self.rows = self._read_rows()

    def paths(self) -> dict[int, list]:
        """paths.jsonl: trial -> its path (a trial run again after a crash between its path
        and its row has two lines: the last is its run's); InputError for a bad line."""
        out: dict[int, list] = {}
        for n, line in _lines(self.paths_file):
            trial = line.get("trial") if isinstance(line, dict) else None
            xyz = line.get("xyz") if isinstance(line, dict) else None
            if trial not in self.trials or isinstance(trial, bool) or xyz is None or not _points(xyz):
                raise InputError(str(self.paths_file), f"line {n}", f"not a path of this campaign's trials ({PATH_FORM}); delete the line")
            out[trial] = xyz
        return out


def check_campaign_folder(out: Path) -> None:
    """Before anything is created (FieldError `out`): every name a campaign writes in `out`
    can be written (no folder where a file goes, no link), its trials' files too, and `out`
    holds nothing a campaign did not make (a new campaign: nothing but a lock left behind)."""
    if out.exists() and not out.is_dir():
        raise FieldError("campaign", "out", f"{out} is not a directory")
    check_not_in_a_campaign(out)
    links = [name for name in OWN if os.path.islink(out / name)]
    if links:
        raise FieldError("campaign", "out", f"{out / links[0]} is a symbolic link: a campaign writes its files in its own folder only")
    try:
        check_folder("out", out, OWN_FILES, OWN_FOLDERS, holds_campaign(out), LOCK)
    except OptionError as err:
        raise FieldError("campaign", "out", err.why) from None
    for name in OWN_FOLDERS:
        with contextlib.suppress(FileNotFoundError):
            odd = next((e.path for e in os.scandir(out / name) if not e.is_file(follow_symlinks=False)), None)
            if odd is not None:
                raise FieldError("campaign", "out", f"{odd} is not a regular file: a campaign writes its trials' files there")


def check_not_in_a_campaign(out: Path, owner: str = "campaign") -> None:
    """FieldError `out` when `out` lies in a campaign's own scenarios/ or rrd/ (they hold its
    trials' files only: a folder made there breaks that campaign's --resume and --report).
    The campaign is known by its record (files.py's `command_record`): a folder named
    scenarios beside a trials.jsonl of the user's is no campaign's. Nor anywhere else inside
    another command's output folder but where that command puts its own (files.py's
    `enclosing_output`: not mc/sub, not a benchmark's conditions/; a benchmark's
    campaigns/PLANNER/CONDITION and a reproduction's montecarlo-* are theirs)."""
    path = Path(os.path.realpath(out))  # a link into such a folder too
    for inner in (path, *path.parents):
        if inner.name in OWN_FOLDERS and command_record(inner.parent, "campaign.json") is not None:
            where = "" if inner == path else f"inside {inner}, "
            why = f"{out} is {where}where the campaign in {inner.parent} keeps its trials' files: choose a folder outside it"
            raise FieldError(owner, "out", why)
    inside = enclosing_output(out)  # any other place inside a command's folder but its own layout
    if inside is not None:
        why = f"{out} is inside {inside[0]}, another command's output folder ({inside[1]}): choose a folder outside it"
        raise FieldError(owner, "out", why)


def _points(xyz) -> bool:
    return isinstance(xyz, list) and all(isinstance(p, list) and len(p) == 3 and all(_number(v) and v is not None for v in p) for p in xyz)


class FolderLock:
    """An exclusive `flock` on DIR/.auvdock.lock (the folder and the file created if
    missing), so two commands never write one output folder: a campaign's, a benchmark's.
    FieldError(`owner`, "out") when another process (or another open in this one) holds it."""

    def __init__(self, out: Path, owner: str):
        self.out, self.path = out, out / LOCK
        self.made = _missing(out)
        out.mkdir(parents=True, exist_ok=True)
        self.created = not os.path.lexists(self.path)
        try:
            self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
        except OSError as err:
            raise FieldError(owner, "out", f"cannot lock {self.path}: {err.strerror or err}") from None
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(self.fd)
            if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                why = f"{out} is in use by another {owner} (it holds {self.path}): wait for it to end, or choose another folder"
                raise FieldError(owner, "out", why) from None
            raise FieldError(owner, "out", f"cannot lock {self.path}: {err.strerror or err}") from None

    def release(self, begun: bool) -> None:
        """Unlock. The lock file stays (removing it could race another process), unless it
        was created here and nothing was `begun`: then it goes, and the folders made here
        (`out` and the parents made for it, the innermost first, each only while empty)."""
        if self.created and not begun:
            with contextlib.suppress(OSError):
                os.unlink(self.path)
                for folder in self.made:
                    os.rmdir(folder)
        os.close(self.fd)


def _missing(folder: Path) -> list[Path]:
    """`folder` and each of its parents that does not exist yet, the innermost first."""
    missing = []
    while not os.path.lexists(folder) and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing
