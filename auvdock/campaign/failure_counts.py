"""A campaign's account of the USBL and the actuator faults (sim/ds_tracker.py,
sim/faults.py): each trial's counts as flat row columns (`usbl_columns`, `fault_columns`),
and their sums over the campaign for summary.json and the printed table
(`usbl_summary`, `summary_lines`).

The row columns of a run with a USBL, each a count over the run:
- `usbl_pings` (retries included), `usbl_retries` (re-interrogations after a lost ping or
  a refused fix), `usbl_fixes` (pings that gave a fix), `usbl_lost_<cause>` for each of
  sim/usbl.py's LOSS_CAUSES (range, zone, uncharted, seabed, dock, other, dropout);
- `usbl_outliers` (fixes the sensor replaced by a multipath outlier),
  `usbl_outliers_rejected` (by the filter's gate or as outside the water column);
- the filter's outcomes `usbl_accepted`, `usbl_rejected`, `usbl_reset`,
  `usbl_implausible`, and `usbl_prior` (1: no fix taken before the start, the first plan
  aimed at the charted DS);
- `usbl_bad_fixes_accepted` (outliers more than 5 sigma off that the filter let through)
  and `usbl_replans_on_bad_fixes` (those that asked for a re-plan: the issue's figure
  that must be 0), `usbl_replans` (re-plans the fixes asked for, every cause).
A run with faults adds `faults` (how many) and `fault_verdict` (the verdict said before T,
or None).
"""

from __future__ import annotations

from ..sim.usbl import LOSS_CAUSES

COUNTS = (
    "pings", "retries", "fixes", "outliers", "outliers_rejected", "accepted", "rejected", "reset", "implausible", "prior",
    "bad_fixes_accepted", "replans_on_bad_fixes",
)  # fmt: skip
FIX_CAUSES = ("fix moved", "fix sharpened", "fix reset")


def usbl_columns(result) -> dict:
    """The row columns of a run's USBL account (module docstring); {} without a USBL."""
    u = result.usbl
    if not u:
        return {}
    out = {f"usbl_{k}": int(u.get(k, 0)) for k in COUNTS}
    out.update({f"usbl_lost_{c}": int(u["lost"].get(c, 0)) for c in LOSS_CAUSES})
    out["usbl_replans"] = int(u.get("replans_asked", 0))
    return out


def fault_columns(result) -> dict:
    """A run with actuator faults: how many, and the verdict said before T (or None)."""
    if not result.faults:
        return {}
    return {"faults": len(result.faults), "fault_verdict": result.fault_verdict}


def usbl_summary(rows: list[dict]) -> dict | None:
    """The campaign's sums of the USBL columns, the trials with a re-plan on a bad fix and
    those that set out on the charted prior and never had a fix accepted (`trials_without_fix`);
    None when no row has a USBL account."""
    mine = [r for r in rows if r.get("usbl_pings") is not None]
    if not mine:
        return None
    keys = [f"usbl_{k}" for k in COUNTS] + [f"usbl_lost_{c}" for c in LOSS_CAUSES] + ["usbl_replans"]
    out: dict = {"trials": len(mine), **{k.removeprefix("usbl_"): sum(int(r[k] or 0) for r in mine) for k in keys}}
    out["trials_replanned_on_bad_fixes"] = [r["trial"] for r in mine if r["usbl_replans_on_bad_fixes"]]
    out["trials_without_fix"] = [r["trial"] for r in mine if r["usbl_prior"] and not (r["usbl_accepted"] or r["usbl_reset"])]
    return out


def fault_summary(rows: list[dict]) -> dict | None:
    """Trials with faults: how many, docked, with a verdict, and missed with none (silent)."""
    mine = [r for r in rows if r.get("faults")]
    if not mine:
        return None
    verdict = [r for r in mine if r.get("fault_verdict")]
    silent = [r["trial"] for r in mine if not r["docked"] and not r.get("fault_verdict")]
    return {"trials": len(mine), "docked": sum(bool(r["docked"]) for r in mine), "verdicts": len(verdict), "missed_without_verdict": silent}


def summary_lines(summary: dict) -> list[str]:
    """The table's lines of the USBL and fault sums (none when the campaign has neither)."""
    lines = []
    u = summary.get("usbl")
    if u:
        lost = ", ".join(f"{c} {u['lost_' + c]}" for c in LOSS_CAUSES if u["lost_" + c])
        lines += [
            f"usbl      {u['pings']} pings ({u['retries']} retries), {u['fixes']} fixes; lost: {lost or 'none'}",
            f"          outliers {u['outliers']} ({u['outliers_rejected']} rejected); filter: accepted {u['accepted']}, rejected {u['rejected']}, "
            f"reset {u['reset']}, implausible {u['implausible']}; set out on the charted prior: {u['prior']} trials, "
            f"no fix accepted all run: {len(u['trials_without_fix'])}{_trials(u['trials_without_fix'])}",
            f"          re-plans on fixes {u['replans']}; bad fixes (outliers > 5 sigma) accepted {u['bad_fixes_accepted']}, "
            f"re-plans on them {u['replans_on_bad_fixes']}{_trials(u['trials_replanned_on_bad_fixes'])}",
        ]
    f = summary.get("faults")
    if f:
        silent = f["missed_without_verdict"]
        lines.append(
            f"faults    {f['trials']} trials with a fault: docked {f['docked']}, a verdict before T {f['verdicts']}, "
            f"missed without a verdict {len(silent)}{_trials(silent)}"
        )
    return lines


def _trials(trials: list) -> str:
    """' (trials 2, 5, ...)', the first ten, or nothing."""
    return f" (trials {', '.join(map(str, trials[:10]))}{', ...' if len(trials) > 10 else ''})" if trials else ""
