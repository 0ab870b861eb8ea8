"""Monte Carlo campaigns of full SITL runs on Dask distributed, as a library (the paper's
Sec. 5.2 and Fig. 21: 200 trials varying the start, 200 varying the dock, all within
Eq. 67):

    from auvdock.campaign import Campaign, run_campaign
    result = run_campaign(Campaign.create("offline", set="both", trials=200), workers=2)
    result.docked, result.summary["sets"]["start"]["metrics"]["drho_m"]

The modules: draws (`Campaign`, `Trial`, the draw sets and how to add one), trial (one
trial on a worker), executor (Dask), store (the campaign's folder), progress, report
(summary.json, trials.parquet, the figures, campaign.rrd) and runner (`run_campaign`).
`auvdock montecarlo` (auvdock/montecarlo.py) is a thin layer over `run_campaign`.

"""

from __future__ import annotations

from . import failure_draw, hazard_draw  # noqa: F401  (register the usbl, faults and hazards sets)
from .draws import Campaign, DrawSet, Trial, register
from .runner import CampaignResult, run_campaign
from .store import Existing

__all__ = ["Campaign", "CampaignResult", "DrawSet", "Existing", "Trial", "register", "run_campaign"]
