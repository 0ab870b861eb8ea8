"""The one seed rule of every command and of the Python API.

A seed is an integer S with 0 <= S < 2**63 (SEED_LIMIT), and a request that flies K runs
with the seeds S, S + 1, ..., S + K - 1 (a campaign's trials, reproduce's campaigns) needs
S + K - 1 < 2**63. Decision: 2**63, not numpy's 128 bits, because every seed a run used is
stored in a 64-bit integer column (trials.parquet) and printed in the command that re-runs
it; one bound for `run`, `montecarlo` and `reproduce` means a seed one command accepts is
never refused by another after minutes of work.
"""

from __future__ import annotations

from .errors import FieldError

SEED_LIMIT = 2**63
SEED_RANGE = "[0, 2**63)"


def check_seeds(seed: int, count: int = 1, what: str = "run") -> int:
    """`seed` if the runs seed .. seed + count - 1 all obey the rule, else FieldError("seed")."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < SEED_LIMIT:
        raise FieldError(what, "seed", f"must be an integer in {SEED_RANGE}, got {seed!r}")
    if seed + count - 1 >= SEED_LIMIT:
        why = f"must be at most 2**63 - {count} = {SEED_LIMIT - count} (its {count} runs use the seeds S .. S + {count - 1}, each below 2**63)"
        raise FieldError(what, "seed", f"{why}, got {seed}")
    return seed
