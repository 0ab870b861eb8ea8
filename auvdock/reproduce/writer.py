"""The report's pieces: its markdown lines, its tables (kept for report.json beside their
markdown) and its figures as PNG, each captioned with the paper's number and the command
that regenerates it alone; the cells' number formats."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

from ..guidance.errata import IDVD_DECISIONS
from .paper import CAPTIONS


def num(value, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{value:.{digits}f}"


def ratio(ours, paper) -> str:
    return "—" if ours is None or paper in (None, 0) else f"{ours / paper:.2f}"


def diff(ours, paper, digits: int = 2) -> str:
    return "—" if ours is None or paper is None else f"{ours - paper:+.{digits}f}"


class Writer:
    """Collects the report's markdown and tables and renders the wanted figures as PNG."""

    def __init__(self, folder: Path, want: set[int] | None, command: str):
        self.folder, self.want, self.command = folder, want, command
        self.tables_wanted = want is None  # --figure N draws its figure alone
        self.lines: list[str] = []
        self.tables: dict[str, dict] = {}
        self.figures: list[str] = []

    def text(self, *lines: str) -> None:
        self.lines += [*lines, ""]

    def figure(self, number: int, build) -> None:
        """Fig. `number` (the paper's numbering): build() -> a Figure or the path of a PNG, only when wanted."""
        if self.want is not None and number not in self.want:
            return
        from .. import figures

        name = f"fig{number:02d}.png"
        made = build()
        if isinstance(made, Path):  # a figure another command drew (the campaign's Fig. 21)
            shutil.copyfile(made, self.folder / name)
        else:
            figures.save(made, self.folder / name)
        self.figures.append(name)
        again = f"{self.command} --figure {number}"
        self.text(f"![Fig. {number}]({name})", "", f"*Fig. {number} (the paper's Fig. {number}).* {CAPTIONS[number]} Regenerate alone: `{again}`")

    def table(self, key: str, title: str, header: list[str], rows: list[list], note: str) -> None:
        """A table with the paper's column(s), ours and their ratio or difference; `note` says why they differ."""
        cells = [[str(c) for c in row] for row in rows]
        self.tables[key] = {"title": title, "header": header, "rows": cells, "note": note}
        md = ["| " + " | ".join(header) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
        md += ["| " + " | ".join(row) + " |" for row in cells]
        self.text(f"**{title}**", "", *md, "", f"*What differs and why:* {note}")


def errata() -> list[str]:
    """The paper's errata and our decisions for IDVD (guidance/errata.py), as markdown bullets."""
    return [d.markdown() for d in IDVD_DECISIONS]
