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
"""

from __future__ import annotations

import enum
import json
import os
from pathlib import Path

from ..errors import FieldError, OptionError
from ..files import atomic_path, check_writable
from .draws import Campaign, Trial


class Existing(enum.Enum):
    REFUSE = "refuse"
    RESUME = "resume"
    RESUME_OR_START = "resume-or-start"


def read_jsonl(path: Path) -> list[dict]:
    """The complete lines of a JSON-lines file (a line cut short by a crash is skipped)."""
    if not path.exists():
        return []
    data = path.read_bytes()
    return [json.loads(line) for line in data[: data.rfind(b"\n") + 1].splitlines() if line.strip()]


def holds_campaign(out: Path) -> bool:
    return (out / "campaign.json").exists() or (out / "trials.jsonl").exists()


class Store:
    """The campaign's directory (see the module docstring)."""

    def __init__(self, campaign: Campaign, existing: Existing = Existing.REFUSE):
        self.c, self.out = campaign, campaign.out
        self.rows_file, self.paths_file = self.out / "trials.jsonl", self.out / "paths.jsonl"
        self.resumed = self._check(existing)
        self.rows = read_jsonl(self.rows_file)

    def _check(self, existing: Existing) -> bool:
        """Whether the folder holds this campaign to resume; refuses what the mode forbids."""
        meta = self.out / "campaign.json"
        if self.out.exists() and not self.out.is_dir():
            raise FieldError("campaign", "out", f"{self.out} is not a directory")
        try:
            check_writable("out", meta)
        except OptionError as err:
            raise FieldError("campaign", "out", err.why) from None
        if not holds_campaign(self.out):
            if existing is Existing.RESUME:
                raise FieldError("campaign", "resume", f"{self.out} holds no campaign to resume (no campaign.json)")
            return False
        if existing is Existing.REFUSE:
            raise FieldError("campaign", "out", f"{self.out} already holds a campaign: resume it, or choose another folder")
        if not meta.exists():
            raise FieldError("campaign", "out", f"{self.out} holds trials.jsonl but no campaign.json: not a campaign to resume; choose another folder")
        try:
            old = json.loads(meta.read_text())
        except (ValueError, OSError) as err:
            raise FieldError("campaign", "resume", f"{meta} is not a campaign's record ({type(err).__name__}); start again in another folder") from None
        for key, value in self.c.identity().items():
            if not isinstance(old, dict) or old.get(key) != value:
                was = old.get(key) if isinstance(old, dict) else None
                raise FieldError("campaign", "out", f"{self.out} holds another campaign ({key} {was!r}, not {value!r}); choose another folder")
        return True

    def begin(self, trials: list[Trial]) -> None:
        """Write campaign.json and the trials' scenario files; cut a line a crash left half-written."""
        (self.out / "scenarios").mkdir(parents=True, exist_ok=True)
        with atomic_path(self.out / "campaign.json") as tmp:
            tmp.write_text(json.dumps(self.c.identity(), indent=1))
        for t in trials:
            if t.changes_scenario:
                with atomic_path(self.out / "scenarios" / f"{t.file}.toml") as tmp:
                    tmp.write_text(t.scenario_text())
        for path in (self.rows_file, self.paths_file):
            if path.exists():
                data = path.read_bytes()
                if not data.endswith(b"\n") and data:
                    with open(path, "r+b") as f:
                        f.truncate(data.rfind(b"\n") + 1)

    @property
    def begun(self) -> bool:
        return (self.out / "campaign.json").exists()

    def append(self, trial: Trial, row: dict, extras: dict) -> None:
        """Path, recording, then the row: a row in trials.jsonl means the trial is done."""
        if "rrd" in extras:
            rrd = self.out / "rrd" / f"{trial.file}.rrd"
            rrd.parent.mkdir(exist_ok=True)
            with atomic_path(rrd) as tmp:
                tmp.write_bytes(extras["rrd"])
            row["rrd"] = str(rrd)
        if "path" in extras:
            _append_line(self.paths_file, {"trial": trial.trial, "xyz": extras["path"]})
        _append_line(self.rows_file, row)
        self.rows.append(row)

    def paths(self) -> dict[int, list]:
        return {p["trial"]: p["xyz"] for p in read_jsonl(self.paths_file)}


def _append_line(path: Path, obj: dict) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(obj, allow_nan=False) + "\n")
        f.flush()
        os.fsync(f.fileno())
