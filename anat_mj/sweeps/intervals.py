"""Confidence intervals for the sweep report's plots.

- :func:`wilson_interval`: a proportion (detection rate, a confusion-matrix cell),
  Wilson score interval. Unlike the normal (Wald) interval it stays inside [0, 1] and
  has a non-zero width at 0/n and n/n, which small sweeps hit all the time.
- :func:`t_interval`: a mean (detection delay over detected runs, the per-run false
  alarm rate), Student's t interval, mean ± t_{1−α/2, n−1} · s / √n. It needs n ≥ 2;
  with one value there is no interval (``None``). Delays are quantised to the control
  tick, so identical delays give a zero-width interval: the data then has no spread
  to estimate, which the plots show as a point without error bar.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from scipy import stats

__all__ = ["t_interval", "wilson_interval"]


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of the proportion k/n.

    Raises:
        ValueError: n < 1 or k outside [0, n].
    """
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"wilson_interval: need 0 <= k <= n and n >= 1, got k={k}, n={n}")
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    low = 0.0 if k == 0 else max(0.0, centre - half)  # exact ends, not 1e-17 off
    high = 1.0 if k == n else min(1.0, centre + half)
    return low, high


def t_interval(values: Sequence[float], confidence: float = 0.95) -> tuple[float, float] | None:
    """Student's t interval of the mean of ``values``; ``None`` for fewer than two."""
    n = len(values)
    if n < 2:
        return None
    mean = math.fsum(values) / n
    sd = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return mean - half, mean + half
