"""`auvdock reproduce`'s command: every option, the campaigns and their folders checked
before any work; the sections written into a staging folder that is published into DIR at
the end (a failure leaves DIR's files as they were); the report's header (the command,
provenance, run time, the errata)."""

from __future__ import annotations

import contextlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ..campaign import Campaign
from ..campaign.executor import check_workers, scheduler_address
from ..campaign.store import check_not_in_a_campaign
from ..errors import OptionError, fields_as_options
from ..files import check_folder, command_record
from .evaluation import SIZES, Context, Sizes, campaigns, check_campaign_folders
from .sections import FIGURES, SECTIONS
from .writer import Writer, errata


def _git(folder: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, timeout=10, check=True).stdout.strip()


def provenance() -> list[str]:
    """Package version, git commit (when the package sits in a git checkout), machine."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ours = version("auvdock")
    except PackageNotFoundError:
        from .. import __version__ as ours
    here = Path(__file__).resolve().parent
    try:
        commit = _git(here, "rev-parse", "HEAD") + (" (with uncommitted changes)" if _git(here, "status", "--porcelain", "--untracked-files=no") else "")
    except (OSError, subprocess.SubprocessError):
        commit = "unknown (not a git checkout)"
    cpu = "unknown"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name"))
    except (OSError, StopIteration):
        cpu = platform.processor() or cpu
    libs = []
    for lib in ("numpy", "scipy", "casadi", "mujoco", "matplotlib"):
        with contextlib.suppress(PackageNotFoundError):
            libs.append(f"{lib} {version(lib)}")
    return [
        f"- auvdock {ours}, git commit {commit}",
        f"- machine: {cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}; Python {platform.python_version()}; {', '.join(libs)}",
    ]


REPORT = ("report.md", "report.json")


def _check(args) -> tuple[Sizes, dict[str, Campaign]]:
    """Every option, the campaigns and their folders, before any work."""
    if args.quick and args.tiny:
        raise OptionError("--tiny", "is the test's sizing; give --quick or --tiny, not both")
    if args.figure is not None and args.figure not in FIGURES:
        raise OptionError("--figure", f"the report draws the paper's Figs. {', '.join(map(str, FIGURES))}; got {args.figure}")
    if args.out == "":
        raise OptionError("--out", "needs a folder name, got ''")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OptionError("--out", f"{out} exists and is not a folder")
    sizes = SIZES["tiny" if args.tiny else "quick" if args.quick else "full"]
    with fields_as_options():
        check_workers(args.workers)
        scheduler_address(None, args.workers)  # --workers with DASK_SCHEDULER_ADDRESS set: refused now, not after minutes of work
        check_not_in_a_campaign(out, "reproduce")
        found = campaigns(sizes, args.seed, out)
        folders = tuple(c.out.name for c in found.values())
        names = (*REPORT, *(f"fig{n:02d}.png" for n in FIGURES))
        # an earlier report here is made again, the other files left alone; without one, a
        # report.md or figure there is the user's, refused as any file this command did not make
        check_folder("--out", out, names, folders, _earlier_reproduction(out))
        _check_same_reproduction(args, sizes, out)
        check_campaign_folders(found)
    return sizes, found


def _check_same_reproduction(args, sizes: Sizes, out: Path) -> None:
    """`--figure N` into a folder whose record is another seed's or size's: refused (the
    figure would sit beside files its report.json does not describe; a whole report's
    campaigns refuse it too, a folder of figures alone has none). A whole run replaces all."""
    record = _record(out)
    if args.figure is None or record is None:
        return
    was, now = (record.get("seed"), record.get("sizes")), (args.seed, json.loads(json.dumps(sizes.__dict__)))
    if was != now:
        said = f"seed {was[0]}, {(was[1] or {}).get('name')} sizes"
        why = f"{out} holds a reproduction of {said}: a figure of seed {args.seed}, {sizes.name} sizes, would sit beside it undescribed; choose another folder"
        raise OptionError("--out", why)


def _record(out: Path) -> dict | None:
    """`out`'s report.json when it is the record a reproduction writes (the command, the
    sizes, the seed: files.py's `command_record`), not merely a file of that name; else None."""
    return command_record(out, "report.json")


def _earlier_reproduction(out: Path) -> bool:
    """Whether `out` holds a reproduction's report, whole or of one figure (its record)."""
    return _record(out) is not None


def command_line(args) -> str:
    size = " --quick" if args.quick else " --tiny" if args.tiny else ""
    return f"auvdock reproduce --out {args.out} --seed {args.seed}{size}"


def _header(args, ctx: Context, wall: float, cpu: float) -> list[str]:
    s = ctx.sizes
    what = {
        "full": "the full evaluation",
        "quick": "the quick evaluation (fewer repeats and trials than the paper; the same figures)",
        "tiny": "the test's sizes: a check that every piece runs, NOT a reproduction",
    }[s.name]
    pieces = "; ".join(f"{k} {v[0]:.1f} s" for k, v in ctx.timings.items())
    return [
        "# The paper's tables and figures, ours beside them",
        "",
        (
            "A reproduction of *IDVD-based trajectory generator for autonomous underwater docking operations* with `auvdock`: "
            "each table gives the paper's figure, ours and their ratio or difference, with a line on what differs and why; "
            "each figure carries the paper's number and the command that regenerates it alone."
        ),
        "",
        (
            f"- command: `{command_line(args)}` ({what}): {s.repeat} solve(s) per Table 1 cell at N = "
            f"{', '.join(map(str, s.node_counts))}; {s.trials} Monte Carlo trials per set; {s.online_seeds} online seeds"
        ),
        *provenance(),
        f"- run time: {wall:.0f} s wall ({wall / 60:.1f} min), {cpu:.0f} s CPU in this process (the campaigns' workers apart); by piece (wall): {pieces}",
        "- timings aside (solve times, run time), the same command writes the same numbers.",
        "",
        "## Errata and decisions",
        "",
        "The paper's equations as we read them; where it is wrong or vague we decided (from `guidance/errata.py`):",
        "",
        *errata(),
        "",
    ]


def _publish(staging: Path, out: Path) -> list[str]:
    """Move every file of the staging folder (report.md, report.json, the figures: the
    files this command names as its output) into `out`, each replacing its namesake."""
    out.mkdir(parents=True, exist_ok=True)
    moved = []
    for item in sorted(staging.iterdir()):
        os.replace(item, out / item.name)
        moved.append(item.name)
    return moved


def _anchor(out: Path) -> Path:
    """The nearest existing folder at or above `out`: the staging folder goes there."""
    p = out if out.exists() else out.parent
    while not p.exists():
        p = p.parent
    return p


def cmd_reproduce(args) -> int:
    sizes, found = _check(args)
    out = Path(args.out)
    staging = Path(tempfile.mkdtemp(prefix=".auvdock-reproduce-", dir=_anchor(out.resolve())))
    try:
        wall0, cpu0 = time.perf_counter(), time.process_time()
        writer = Writer(staging, None if args.figure is None else {args.figure}, command_line(args))
        with contextlib.closing(Context(sizes, args.seed, args.workers, found)) as ctx:  # closed: the campaigns' cluster
            for title, section, figs in SECTIONS:
                if args.figure is not None and args.figure not in figs:
                    continue
                start = time.perf_counter()
                writer.text(f"## {title}")
                section(ctx, writer)
                print(f"reproduce: {title}: {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
        wall = time.perf_counter() - wall0
        meta = {"command": command_line(args), "sizes": sizes.__dict__, "seed": args.seed, "wall_s": wall, "figures": writer.figures}
        if args.figure is None:
            (staging / "report.md").write_text("\n".join(_header(args, ctx, wall, time.process_time() - cpu0) + writer.lines))
            (staging / "report.json").write_text(json.dumps(meta | {"tables": writer.tables}, indent=1))
        elif "tables" not in (_record(out) or {}):  # a whole report's record stays; else this run's is the folder's, with the figures before it
            figures = sorted({*(_record(out) or {}).get("figures", []), *writer.figures})
            (staging / "report.json").write_text(json.dumps(meta | {"command": f"{command_line(args)} --figure {args.figure}", "figures": figures}, indent=1))
        moved = _publish(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    print(f"written {out}/: {', '.join(m for m in moved if m.endswith(('.md', '.png')))}")
    return 0
