"""The base material as a pavement engineer describes it: a sieve analysis (report Chapters 2-3).

Grading number GN (Oman; report eq. 1), coarse grading number CGN (the first four sieves, report
Chapter 3 / Appendix B), the MnDOT Class 5 band (report Table 1), and the DEM particle classes
from the coarse part of a sieve curve (report Table 2: one class between consecutive coarse
sieves, its diameter the geometric mean of the two openings, its share the mass retained; the
part below the last coarse sieve is not modelled explicitly, it is the fines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SIEVES_MM = (25.0, 19.0, 9.5, 4.75, 2.0, 0.425, 0.075)   # the seven sieves of the GN
COARSE = 4                                              # 25, 19, 9.5 and 4.75 mm

# report Table 1: percent finer, (low, high), per sieve
CLASS_5 = ((100.0, 100.0), (90.0, 100.0), (50.0, 90.0), (35.0, 80.0), (20.0, 65.0), (10.0, 35.0), (3.0, 10.0))


def _check(passing: tuple[float, ...], n: int) -> None:
    if len(passing) != n:
        raise ValueError(f"give percent passing for {n} sieves {SIEVES_MM[:n]} mm, got {len(passing)}")
    if any(not 0.0 <= p <= 100.0 for p in passing):
        raise ValueError("percent passing must lie in [0, 100]")
    if any(b > a + 1e-9 for a, b in zip(passing, passing[1:])):
        raise ValueError("percent passing must not grow as the sieves get finer")


def grading_number(passing: tuple[float, ...]) -> float:
    """GN = sum of percent passing the seven sieves / 100 (report eq. 1)."""
    _check(passing, len(SIEVES_MM))
    return sum(passing) / 100.0


def coarse_grading_number(passing: tuple[float, ...]) -> float:
    """CGN: the same sum over the four coarse sieves, 25 to 4.75 mm."""
    _check(passing[:COARSE], COARSE)
    return sum(passing[:COARSE]) / 100.0


def outside_class_5(passing: tuple[float, ...]) -> list[str]:
    """The sieves where a curve leaves the Class 5 band (empty: it lies inside)."""
    _check(passing, len(SIEVES_MM))
    return [f"{s:g} mm: {p:g} % not in {lo:g}-{hi:g} %" for s, p, (lo, hi) in zip(SIEVES_MM, passing, CLASS_5)
            if not lo <= p <= hi]


@dataclass(frozen=True)
class DemClasses:
    radii_m: tuple[float, ...]
    volume_fractions: tuple[float, ...]   # of the explicit (coarse) particles
    fines_pct: float                      # mass below the last coarse sieve, modelled implicitly


def dem_classes(passing: tuple[float, ...], top_mm: float | None = None) -> DemClasses:
    """DEM size classes from the coarse sieves (report Table 2); ``top_mm`` is the largest
    particle (default: the 25 mm sieve)."""
    _check(passing[:COARSE], COARSE)
    sizes = ((top_mm or SIEVES_MM[0]),) + SIEVES_MM[1:COARSE]
    retained = [a - b for a, b in zip(passing[:COARSE], passing[1:COARSE])]
    coarse = sum(retained)
    if coarse <= 0.0:
        raise ValueError("no material between 25 and 4.75 mm: nothing for the DEM to model explicitly")
    classes = [(0.5e-3 * math.sqrt(a * b), r) for a, b, r in zip(sizes, sizes[1:], retained) if r > 0.0]
    return DemClasses(tuple(d for d, _ in classes), tuple(r / coarse for _, r in classes), passing[COARSE - 1])
