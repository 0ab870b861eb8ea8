"""A campaign's progress: trials done, docked so far, elapsed, remaining; a bar on a
terminal, else one line a trial."""

from __future__ import annotations

import math
import sys
import time


def clock(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """Trials done, docked so far, elapsed, remaining: a bar on a terminal, else a line a trial."""

    def __init__(self, total: int, rows: list[dict], stream=sys.stdout):
        self.total, self.stream, self.tty = total, stream, stream.isatty()
        self.done, self.docked = len(rows), sum(bool(r["docked"]) for r in rows)
        self.start_done, self.t0 = self.done, time.perf_counter()
        if self.tty:
            self._bar()

    def update(self, row: dict) -> None:
        self.done += 1
        self.docked += bool(row["docked"])
        if self.tty:
            self._bar()
            return
        if row["status"] == "failed":
            what = f"FAILED {row['error']}"
        else:
            drho, dpsi = (math.inf if row[k] is None else row[k] for k in ("drho_m", "dpsi_deg"))
            what = f"{'docked' if row['docked'] else 'NOT docked'}  drho {drho:.3f} m  dpsi {dpsi:.2f} deg"
        where = f"trial {row['trial']} ({row['set']} {row['index']})"
        print(f"[{self.done}/{self.total}] {where}: {what}   docked {self.docked}/{self.done}, elapsed {self._times()}", file=self.stream, flush=True)

    def _times(self) -> str:
        elapsed = time.perf_counter() - self.t0
        ran = self.done - self.start_done
        left = elapsed / ran * (self.total - self.done) if ran else math.nan
        return f"{clock(elapsed)}, remaining {clock(left) if math.isfinite(left) else '?'}"

    def _bar(self) -> None:
        filled = int(30 * self.done / max(self.total, 1))
        line = f"\r[{'#' * filled}{'.' * (30 - filled)}] {self.done}/{self.total} trials  docked {self.docked}  elapsed {self._times()}"
        self.stream.write(line.ljust(100))
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
