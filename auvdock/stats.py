"""Binomial proportions: Wilson's score interval (Wilson 1927), the one interval used for
every success rate (the benchmark's scores, a sweep's envelope): it keeps its coverage at 0
or n successes in n, where the normal approximation collapses to a point."""

from __future__ import annotations

import math

Z95 = 1.959963984540054  # the standard normal's 97.5% quantile


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval of a binomial proportion k / n; it holds k / n (exactly so:
    at k = n the sum centre + half rounds to just below 1, which a bar's error drawn as
    high - k / n would make negative)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))
