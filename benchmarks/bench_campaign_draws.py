"""CPU time to draw and validate a campaign's trials before any runs (auvdock/campaign/draws.py's
`trial_list`: each drawn scenario through the scenario loader), per trial, at the bound: the
offline scenario's `both` set, and a sweep of 100 x 100 grid points of tests/data/short.toml
(one seed each: every trial its own scenario).

    python benchmarks/bench_campaign_draws.py [TRIALS_PER_SET]
"""

import _onecore  # noqa: F401, I001  (one core, before numpy)
import sys
import time
from pathlib import Path

from auvdock.campaign.draws import MAX_TRIALS, Campaign, trial_list
from auvdock.campaign.sweep import parse_axis

SHORT = Path(__file__).resolve().parents[1] / "tests" / "data" / "short.toml"


def timed(c: Campaign) -> tuple[int, float]:
    t0 = time.process_time()
    n = len(trial_list(c))
    return n, time.process_time() - t0


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else MAX_TRIALS
    count, cpu = timed(Campaign.create("offline", "both", n, 0, None, "/nonexistent/mc"))
    print(f"{count} trials (offline, --set both, {n} per set): {cpu:.2f} s CPU, {1e3 * cpu / count:.3f} ms a trial")
    sweep = (parse_axis("dock.y=0:1:100"), parse_axis("dock.x=11:13:100"))
    count, cpu = timed(Campaign.create(str(SHORT), None, 1, 0, None, "/nonexistent/mc", sweep=sweep))
    print(f"{count} trials (short.toml, --sweep dock.y=0:1:100 --sweep dock.x=11:13:100): {cpu:.2f} s CPU, {1e3 * cpu / count:.3f} ms a trial")


if __name__ == "__main__":
    main()
