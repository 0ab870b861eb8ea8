"""CPU time to draw and validate a campaign's trials before any runs (auvdock/campaign/draws.py's
`trial_list`: each drawn scenario through the scenario loader), per trial, at the bound.

    python benchmarks/bench_campaign_draws.py [TRIALS_PER_SET]
"""

import _onecore  # noqa: F401, I001  (one core, before numpy)
import sys
import time

from auvdock.campaign.draws import MAX_TRIALS, Campaign, trial_list


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else MAX_TRIALS
    c = Campaign.create("offline", "both", n, 0, None, "/nonexistent/mc")
    t0 = time.process_time()
    trials = trial_list(c)
    cpu = time.process_time() - t0
    print(f"{len(trials)} trials (offline, --set both, {n} per set): {cpu:.2f} s CPU, {1e3 * cpu / len(trials):.3f} ms a trial")


if __name__ == "__main__":
    main()
