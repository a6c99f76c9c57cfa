"""Particle mixtures (report 3.1, Appendix C.3.1) and the suspended initial
arrangement of the drop stage (report 4.2.1).

A mixture is up to five size classes, each a mean radius and a volume
fraction, every class with the same relative polydispersity (radius uniform
in r (1 +- p), PFC macro dp_generateparticles, 10 % by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granlab.errors import ConfigError

MAX_CLASSES = 5  # the PFC macros allow up to five mean sizes


@dataclass(frozen=True)
class Suspension:
    """Particles suspended at random in the container before the drop."""

    radius: np.ndarray      # (N,) m
    position: np.ndarray    # (N, 3) m
    velocity: np.ndarray    # (N, 3) m/s
    column_height_m: float


def class_counts(count: int, radii: tuple[float, ...], fractions: tuple[float, ...],
                 polydispersity: float) -> list[int]:
    """Particles per class so that class volumes follow the volume fractions.

    N_k proportional to f_k / <r^3>_k, with <r^3> of a radius uniform in
    r (1 +- p): r^3 (1 + p^2) (exact mean of (1 + u)^3, u ~ U(-p, p)).
    Rounded by largest remainder so that the counts sum to ``count``.
    """
    mean_cube = [r**3 * (1.0 + polydispersity**2) for r in radii]
    weights = np.array([f / m for f, m in zip(fractions, mean_cube)])
    exact = count * weights / weights.sum()
    counts = np.floor(exact).astype(int)
    order = np.argsort(-(exact - counts))
    counts[order[: count - counts.sum()]] += 1
    return counts.tolist()


def sample_radii(rng: np.random.Generator, counts: list[int], radii: tuple[float, ...],
                 polydispersity: float) -> np.ndarray:
    parts = [r * (1.0 + rng.uniform(-polydispersity, polydispersity, n)) for r, n in zip(radii, counts)]
    return np.concatenate(parts)


def particle_volume(radius: np.ndarray) -> float:
    return float(np.sum(4.0 / 3.0 * math.pi * radius**3))


def column_height(radius: np.ndarray, container_radius: float, solid_fraction: float) -> float:
    """Height of a cylinder column that holds the particles at the given solid fraction."""
    return particle_volume(radius) / (solid_fraction * math.pi * container_radius**2)


def suspend(rng: np.random.Generator, radius: np.ndarray, container_radius: float,
            solid_fraction: float, gap_m: float, speed_m_s: float, max_tries: int = 200) -> Suspension:
    """Random sequential placement without overlap, largest particles first.

    The column is only as tall as the count needs at ``solid_fraction`` (DESIGN 5:
    model only what the scene needs; the PFC macro used a 10 m cylinder). In a narrow
    cylinder, where the wall keeps centres off a large part of the section, a column that
    cannot take every particle is made 10 % taller and filled again (up to 20 times).
    ``gap_m`` keeps particles clear of each other and of the wall.
    """
    order = np.argsort(-radius)
    radius = radius[order]
    height = column_height(radius, container_radius, solid_fraction)
    for _ in range(20):
        positions = _place(rng, radius, container_radius, height, gap_m, max_tries)
        if positions is not None:
            velocity = rng.uniform(-speed_m_s, speed_m_s, (len(radius), 3))
            return Suspension(radius, positions, velocity, height)
        height *= 1.1
    raise ConfigError(f"could not place {len(radius)} particles in a {container_radius} m radius column "
                      f"even at solid fraction {solid_fraction / 1.1**20:.3g}; widen container.radius_m")


def _place(rng: np.random.Generator, radius: np.ndarray, container_radius: float, height: float,
           gap_m: float, max_tries: int) -> np.ndarray | None:
    """Centres of the particles in a column of the given height, or None when one does not fit."""
    rmax = float(radius.max())
    cell = 2.0 * rmax + gap_m
    positions = np.empty((len(radius), 3))
    grid: dict[tuple[int, int, int], list[int]] = {}
    for i, r in enumerate(radius):
        reach = container_radius - r - gap_m
        for _ in range(max_tries):
            rho = reach * math.sqrt(rng.uniform())
            phi = rng.uniform(0.0, 2.0 * math.pi)
            p = np.array([rho * math.cos(phi), rho * math.sin(phi), rng.uniform(r + gap_m, height - r)])
            key = tuple((p // cell).astype(int))
            near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                    for j in grid.get((key[0] + dx, key[1] + dy, key[2] + dz), ())]
            if near:
                d = np.linalg.norm(positions[near] - p, axis=1)
                if np.any(d < radius[near] + r + gap_m):
                    continue
            positions[i] = p
            grid.setdefault(key, []).append(i)
            break
        else:
            return None
    return positions
