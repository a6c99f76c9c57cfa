"""The chaos floor as a test: whether a difference between two runs, or between a run and a
published value, is beyond the spread that copies of one bed disturbed by 1e-9 m already show.

A DEM bed is chaotic: a round-off-sized move of every particle gives another Delta (docs/results.md),
so a difference is a result only where it exceeds that spread. The tests are Student's t at the
two-sided 5 % level: two runs with copies by Welch's test, a single run against another's copies
by the prediction interval of one more copy, a run against the midpoint of two codes' values on
the ratio scale (log), where E_LWD ~ 1/Delta gives Delta and E_LWD one answer."""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass

LEVEL = 0.05                     # two-sided


def _beta_fraction(x: float, a: float, b: float) -> float:
    """The continued fraction of the incomplete beta function, modified Lentz (Press et al.,
    Numerical Recipes, 3rd ed., 6.4; Abramowitz and Stegun 26.5.8)."""
    tiny, eps = 1e-300, 1e-15
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= c * d
        if abs(c * d - 1.0) < eps:
            return h
    raise ArithmeticError(f"incomplete beta fraction did not converge at x={x}, a={a}, b={b}")


def incomplete_beta(x: float, a: float, b: float) -> float:
    """The regularised incomplete beta function I_x(a, b) (Numerical Recipes 6.4)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_fraction(x, a, b) / a
    return 1.0 - front * _beta_fraction(1.0 - x, b, a) / b


def t_two_sided(t: float, df: float) -> float:
    """P(|T| > |t|) for Student's t with df degrees of freedom: I_{df/(df+t^2)}(df/2, 1/2)
    (Abramowitz and Stegun 26.7.1 with 26.5.27)."""
    return incomplete_beta(df / (df + t * t), 0.5 * df, 0.5)


@dataclass(frozen=True)
class Sample:
    """One result over a run and its copies."""

    values: tuple[float, ...]

    @property
    def n(self) -> int:
        return len(self.values)

    @property
    def mean(self) -> float:
        return statistics.fmean(self.values)

    @property
    def sd(self) -> float:
        return statistics.stdev(self.values) if self.n > 1 else 0.0

    @property
    def floor(self) -> bool:
        """Whether the copies measure a spread: two or more that differ (copies that share the
        stage a result comes from all give its one value)."""
        return self.n > 1 and self.sd > 0.0

    @property
    def why_no_floor(self) -> str:
        return "a single run" if self.n == 1 else "its copies share the stage it comes from"

    def text(self, digits: int = 4) -> str:
        if self.n == 1:
            return f"{self.mean:.{digits}g}"
        return f"{self.mean:.{digits}g} +- {self.sd:.2g} (n {self.n})"


@dataclass(frozen=True)
class Verdict:
    """A test's outcome: the statistic and its tail probability, or why there is none."""

    t: float | None = None
    df: float | None = None
    p: float | None = None
    why_not: str = ""

    @property
    def beyond(self) -> bool:
        return self.p is not None and self.p < LEVEL

    def text(self) -> str:
        if self.p is None:
            return f"no floor: {self.why_not}"
        return f"{'beyond' if self.beyond else 'within'} the floor (p {self.p:.2g})"


def _verdict(t: float, df: float) -> Verdict:
    return Verdict(t, df, t_two_sided(t, df))


def difference(a: Sample, b: Sample) -> Verdict:
    """Whether the means of a and b differ beyond the floor: Welch's t (Welch 1947) with the
    Welch-Satterthwaite degrees of freedom when both have a spread; a single run (or copies that
    all share its value) against the other's copies by the prediction interval of one more copy,
    t = (x - mean) / (s sqrt(1 + 1/n)), df = n - 1 (the floor a property of the bed, one for both)."""
    if a.floor and b.floor:
        va, vb = a.sd ** 2 / a.n, b.sd ** 2 / b.n
        df = (va + vb) ** 2 / (va ** 2 / (a.n - 1) + vb ** 2 / (b.n - 1))
        return _verdict((a.mean - b.mean) / math.sqrt(va + vb), df)
    one, copies = (a, b) if b.floor else (b, a)
    if not copies.floor:
        return Verdict(why_not=f"A: {a.why_no_floor}; B: {b.why_no_floor}")
    sign = 1.0 if one is a else -1.0
    return _verdict(sign * (one.mean - copies.mean) / (copies.sd * math.sqrt(1.0 + 1.0 / copies.n)), copies.n - 1)


def paired(a: Sample, b: Sample) -> Verdict:
    """Whether b differs from a beyond the spread of their pairwise differences (the same beds or
    seeds run two ways: a sweep's members before and after a change): Student's paired t,
    df = n - 1."""
    if a.n != b.n or a.n < 2:
        return Verdict(why_not=f"paired samples of {a.n} and {b.n}: give two or more pairs")
    d = Sample(tuple(y - x for x, y in zip(a.values, b.values)))
    if not d.floor:
        return Verdict(why_not="every pair differs alike")
    return _verdict(d.mean / (d.sd / math.sqrt(d.n)), d.n - 1)


@dataclass(frozen=True)
class Nearer:
    """Which of two published values a sample is nearer to, on the ratio scale."""

    name: str                # the nearer one
    ratios: dict[str, float]  # each value's distance as a ratio >= 1 (max(x/v, v/x))
    verdict: Verdict         # the sample's mean (of logs) against the midpoint between the two

    def text(self) -> str:
        far = ", ".join(f"{k} x{r:.2f}" for k, r in self.ratios.items())
        return f"{self.name} ({far}): {self.verdict.text()}"


def nearer(sample: Sample, published: dict[str, float]) -> Nearer:
    """The published value (of two) the sample is nearer to as a ratio; beyond the floor when the
    mean of the copies' logarithms is off the two values' geometric midpoint by more than its
    standard error allows (one-sample t, df = n - 1)."""
    (name_a, va), (name_b, vb) = published.items()
    logs = Sample(tuple(math.log(v) for v in sample.values))
    mid = 0.5 * (math.log(va) + math.log(vb))
    closer = name_a if (logs.mean - mid) * (math.log(va) - mid) > 0.0 else name_b
    ratios = {k: math.exp(abs(logs.mean - math.log(v))) for k, v in published.items()}
    if not logs.floor:
        return Nearer(closer, ratios, Verdict(why_not=sample.why_no_floor))
    return Nearer(closer, ratios, _verdict((logs.mean - mid) / (logs.sd / math.sqrt(logs.n)), logs.n - 1))
