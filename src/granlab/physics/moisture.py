"""Moisture models I, II and III of the report (Chapters 5-7, DESIGN 2) as calculators.

Each returns the force parameters that pair granlab/hill takes; the force laws themselves
are here too, written independently of the C++ plugin, so that tests can compare the two.
SI units unless a name says otherwise (kPa, percent).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from granlab.physics.cells import candidate_pairs

GAMMA_WATER_N_M = 0.0756   # report 5.2: water at room temperature
RHO_WATER_KG_M3 = 1000.0


# ---- the force laws of pair granlab/hill (s = half the surface gap, < 0 for an overlap) -------

def exponential_force(s, fmax: float, rm: float, scr: float):
    """PFC form, memo eq. 10: Fmax when overlapping, Fmax exp(-s/Rm) for 0 <= s < Scr, 0 beyond (N).
    Takes numbers or arrays (the reference kernel)."""
    s = np.asarray(s, dtype=float)
    return np.where(s < 0.0, fmax, np.where(s < scr, fmax * np.exp(-np.maximum(s, 0.0) / rm), 0.0))


def suction_force(s, ri, rj, tau_pa: float):
    """Models II/III, report eqs. 19-20: Fmax = tau pi R0^2 decaying over R0 = (Ri + Rj)/2,
    active while the gap 2s < R0 (N). Numbers or arrays."""
    s = np.asarray(s, dtype=float)
    r0 = 0.5 * (np.asarray(ri, dtype=float) + rj)
    f0 = tau_pa * math.pi * r0 * r0
    return np.where(s < 0.0, f0, np.where(2.0 * s < r0, f0 * np.exp(-np.maximum(s, 0.0) / r0), 0.0))


def rupture_gap(volume: float, theta: float = 0.0) -> float:
    """Full surface gap at which a bridge of this volume breaks (Lian et al. 1993) (m)."""
    return (1.0 + 0.5 * theta) * volume ** (1.0 / 3.0)


def derjaguin_radius(ri: float, rj: float) -> float:
    """Equal-sphere radius standing for an unequal pair (Derjaguin; as YADE and MercuryDPM take it);
    rj = inf (a plane) gives 2 ri."""
    return 2.0 * ri / (1.0 + ri / rj)


def meniscus(phi: float, s: float, r: float, theta: float) -> tuple[float, float]:
    """Principal radii r1 (meridian) and r2 (neck) of the toroidal bridge, report eqs. 10-11."""
    r1 = (s + r * (1.0 - math.cos(phi))) / math.cos(phi + theta)
    return r1, r * math.sin(phi) - r1 * (1.0 - math.sin(phi + theta))


def toroid_volume(phi: float, s: float, r: float, theta: float) -> float:
    """Liquid volume between two equal spheres inside the toroidal meniscus (m3): the solid of
    revolution under the meniscus arc from the mid-plane to the contact line, less the two
    spherical caps, integrated in closed form."""
    r1, r2 = meniscus(phi, s, r, theta)
    zc = s + r * (1.0 - math.cos(phi))
    a = r1 + r2
    q = math.sqrt(max(0.0, r1 * r1 - zc * zc))
    ring = math.pi * ((a * a + r1 * r1) * zc - zc**3 / 3.0 - a * (zc * q + r1 * r1 * math.asin(min(1.0, zc / r1))))
    h = r * (1.0 - math.cos(phi))
    return 2.0 * (ring - math.pi * h * h * (3.0 * r - h) / 3.0)


def report_eq12_volume(phi: float, s: float, r: float, theta: float) -> float:
    """The bridge volume as printed in report eq. 12 (after Muguruma et al. 2000), for comparison."""
    r1, r2 = meniscus(phi, s, r, theta)
    return 2.0 * math.pi * r * (r1 * r1 * ((1.0 + s / r) - (r1 + r2) / r * (math.pi / 2.0 - phi))
                                - s * s * (s / r + 3.0) / 3.0)


def _bisect(f, lo: float, hi: float) -> float:
    """Root of an increasing f on [lo, hi] to machine precision."""
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


PHI_EDGE = 1e-6   # radians kept off the ends of the half-filling angle's range


def filling_angle(volume: float, s: float, r: float, theta: float) -> float | None:
    """Half-filling angle phi whose toroid holds this volume at half gap s (report 5.1), on the
    branch with an open neck (r2 >= 0); None when even the thinnest such bridge holds more."""
    lo, hi = PHI_EDGE, 0.5 * math.pi - theta - PHI_EDGE
    if meniscus(lo, s, r, theta)[1] < 0.0:
        lo = _bisect(lambda p: meniscus(p, s, r, theta)[1], lo, hi)
    if toroid_volume(lo, s, r, theta) > volume:
        return None
    return _bisect(lambda p: toroid_volume(p, s, r, theta) - volume, lo, hi)


def bridge_force(s: float, ri: float, rj: float, volume: float, theta: float, gamma: float) -> float:
    """Model I: toroidal liquid bridge force (report eq. 9, gorge method), at contact for an
    overlap, zero beyond the rupture gap (N)."""
    s = max(s, 0.0)
    if 2.0 * s >= rupture_gap(volume, theta):
        return 0.0
    r = derjaguin_radius(ri, rj)
    phi = filling_angle(volume, s, r, theta)
    if phi is None:
        return 0.0
    r1, r2 = meniscus(phi, s, r, theta)
    return math.pi * gamma * r2 * (r1 + r2) / r1


# ---- Model I: liquid bridges from the gravimetric moisture (report 5.1, 5.2) ----------------

def scaled_surface_tension(r_dem_m: float, r_prototype_m: float, gamma: float = GAMMA_WATER_N_M) -> float:
    """gamma_DEM = (R_DEM / R_prototype)^2 gamma, report eq. 13 (gamma* = 7.56 N/m for 10 mm / 1 mm)."""
    return (r_dem_m / r_prototype_m) ** 2 * gamma


# how many shares of the water each near pair takes (model_one's count)
BRIDGE_ENDS = {"pairs": 1, "ends": 2}


@dataclass(frozen=True)
class BridgeModel:
    volume_m3: float      # volume of one bridge
    scr_m: float          # critical half separation: V = (2 Scr)^3 (report 5.1, theta ~ 0)
    bridges: int          # near pairs holding a bridge (gap below 2 Scr, overlapping pairs included)
    fmax_n: float         # bridge force at contact for the volume-averaged radius
    gamma_n_m: float


def model_one(moisture_gravimetric: float, radii_m: np.ndarray, pair_gaps_m: np.ndarray, gamma_n_m: float,
              solid_density_kg_m3: float = 2650.0, theta: float = 0.0, iterations: int = 100,
              count: str = "pairs") -> BridgeModel:
    """Bridge volume and rupture distance from the moisture and the bed's near-pair gaps (report 5.1).

    The water (w_g times the solids' mass) is shared equally by the pairs whose surface gap is
    below the rupture distance 2 Scr; V = (2 Scr)^3; iterate until the count of bridges and the
    volume agree. ``pair_gaps_m`` are the full surface gaps of the bed's pairs (negative: overlap).
    ``count = "ends"`` divides the water by each particle's near pairs summed over the particles
    (every bridge twice): the report's 8 % example (App. C, Figs. 106, 127: Scr 1.0647 mm) follows
    from that count, not from the pairs' (docs/validation.md).
    """
    if not 0.0 < moisture_gravimetric < 1.0:
        raise ValueError(f"gravimetric moisture {moisture_gravimetric} must be a fraction in (0, 1)")
    if count not in BRIDGE_ENDS:
        raise ValueError(f"bridge count {count!r}: choose one of {', '.join(BRIDGE_ENDS)}")
    radii = np.asarray(radii_m, dtype=float)
    gaps = np.sort(np.asarray(pair_gaps_m, dtype=float))
    water = moisture_gravimetric * solid_density_kg_m3 * float(np.sum(4.0 / 3.0 * np.pi * radii**3)) / RHO_WATER_KG_M3
    n = max(1, int(np.searchsorted(gaps, 0.0, side="right")))  # start from the touching pairs
    for _ in range(iterations):
        volume = water / (BRIDGE_ENDS[count] * n)
        scr = 0.5 * volume ** (1.0 / 3.0)
        n_new = max(1, int(np.searchsorted(gaps, 2.0 * scr, side="left")))
        if n_new == n:
            break
        n = n_new
    rm = volume_averaged_radius(radii)
    fmax = bridge_force(0.0, rm, rm, volume, theta, gamma_n_m)
    return BridgeModel(volume, scr, n, fmax, gamma_n_m)


def volume_averaged_radius(radii_m: np.ndarray) -> float:
    """R_m of the PFC macros: the radius averaged by particle volume (DESIGN 2)."""
    r = np.asarray(radii_m, dtype=float)
    return float(np.sum(r**4) / np.sum(r**3))


# ---- Model II: suction from Gupta and Larson (1979), report 6.1-6.2 --------------------------

# psi (kPa): a (sand), b (silt), c (clay), d (organic matter), e (bulk density); theta_v =
# a Sand% + b Silt% + c Clay% + d OM% + e rho_b (g/cm3); Gupta and Larson 1979, Water Resour. Res. 15:1633 (the 400 kPa row
# with e = -0.204e-2, see there)
GUPTA_LARSON = (
    (4, 7.053e-3, 10.242e-3, 10.070e-3, 6.333e-3, -32.120e-2),
    (7, 5.678e-3, 9.228e-3, 9.135e-3, 6.103e-3, -26.960e-2),
    (10, 5.018e-3, 8.548e-3, 8.833e-3, 4.966e-3, -24.230e-2),
    (20, 3.890e-3, 7.066e-3, 8.408e-3, 2.817e-3, -18.780e-2),
    (33, 3.075e-3, 5.886e-3, 8.039e-3, 2.208e-3, -14.340e-2),
    (60, 2.181e-3, 4.557e-3, 7.557e-3, 2.191e-3, -9.276e-2),
    (100, 1.563e-3, 3.620e-3, 7.154e-3, 2.388e-3, -5.759e-2),
    (200, 0.932e-3, 2.643e-3, 6.636e-3, 2.717e-3, -2.214e-2),
    (400, 0.483e-3, 1.943e-3, 6.128e-3, 2.925e-3, -0.204e-2),
    (700, 0.214e-3, 1.538e-3, 5.908e-3, 2.855e-3, 1.530e-2),
    (1000, 0.076e-3, 1.334e-3, 5.802e-3, 2.653e-3, 2.145e-2),
    (1500, -0.059e-3, 1.142e-3, 5.766e-3, 2.228e-3, 2.671e-2),
)
DEFAULT_BULK_DENSITY_G_CM3 = 1.59   # reproduces the report's Table 4 (tests/test_moisture_models.py)


def retention_curve(sand_pct: float, silt_pct: float, clay_pct: float = 0.0, organic_pct: float = 0.0,
                    bulk_density_g_cm3: float = DEFAULT_BULK_DENSITY_G_CM3) -> tuple[np.ndarray, np.ndarray]:
    """Volumetric water content (fraction) at each of the table's potentials (kPa), report eq. 15."""
    total = sand_pct + silt_pct + clay_pct
    if abs(total - 100.0) > 1e-6:
        raise ValueError(f"sand + silt + clay = {total} %, must be 100 % (report eq. 15)")
    psi = np.array([row[0] for row in GUPTA_LARSON], dtype=float)
    theta = np.array([a * sand_pct + b * silt_pct + c * clay_pct + d * organic_pct + e * bulk_density_g_cm3
                      for _, a, b, c, d, e in GUPTA_LARSON])
    return psi, theta


def suction_kpa(moisture_volumetric: float, sand_pct: float, silt_pct: float, clay_pct: float = 0.0,
                organic_pct: float = 0.0, bulk_density_g_cm3: float = DEFAULT_BULK_DENSITY_G_CM3) -> float:
    """Matric suction (kPa) at which the Gupta-Larson curve holds this volumetric moisture,
    interpolated linearly in kPa between the table's potentials (Gupta and Larson 1979)."""
    psi, theta = retention_curve(sand_pct, silt_pct, clay_pct, organic_pct, bulk_density_g_cm3)
    if not theta[-1] <= moisture_volumetric <= theta[0]:
        raise ValueError(f"volumetric moisture {moisture_volumetric:.3f} is outside the Gupta-Larson range "
                         f"{theta[-1]:.3f}-{theta[0]:.3f} for this soil (4-1500 kPa)")
    # theta falls as psi grows: interpolate on the reversed arrays
    return float(np.interp(moisture_volumetric, theta[::-1], psi[::-1]))


def dem_suction_kpa(suction_prototype_kpa: float, r_dem_m: float = 5e-3, r_prototype_m: float = 1e-3) -> float:
    """tau_DEM,eq = suction R_DEM / R_prototype, report eq. 18 (factor 5: 10 mm model, 2 mm sand)."""
    return suction_prototype_kpa * r_dem_m / r_prototype_m


def model_two(moisture_volumetric: float, silt_pct: float, clay_pct: float = 0.0, organic_pct: float = 0.0,
              bulk_density_g_cm3: float = DEFAULT_BULK_DENSITY_G_CM3, scale: float = 5.0) -> float:
    """Model II: tau_DEM,eq (kPa) of a sand-silt-clay soil at this volumetric moisture (report 6.2)."""
    sand = 100.0 - silt_pct - clay_pct
    return scale * suction_kpa(moisture_volumetric, sand, silt_pct, clay_pct, organic_pct, bulk_density_g_cm3)


# ---- Model III: suction per moisture level and friction for fines (report Chapter 7) --------

@dataclass(frozen=True)
class ModelThree:
    tau_kpa: float       # tau_DEM,eq standing for the moisture level
    friction: float      # particle friction coefficient standing for the fines


def model_three(tau_kpa: float, friction: float) -> ModelThree:
    """Model III (report 7.1, Table 5): the moisture level sets tau_DEM,eq, the fines the friction."""
    if tau_kpa < 0.0:
        raise ValueError(f"tau {tau_kpa} kPa must be >= 0")
    if not 0.0 <= friction <= 2.0:
        raise ValueError(f"friction {friction} must be in [0, 2]")
    return ModelThree(tau_kpa, friction)


# ---- what pair granlab/hill is given ---------------------------------------------------------

@dataclass(frozen=True)
class PairMoisture:
    """The moisture term of pair granlab/hill for a stage, derived from [moisture]."""

    args: str             # after 'pair_style granlab/hill moisture'
    reach_m: float        # largest surface gap with attraction (added to the neighbour skin)
    friction: float | None  # Model III: particle friction standing for the fines
    note: str             # how the numbers were obtained (stage log, manifest)
    held: bool = False    # bridges on contact: the list is the dry one, bridged pairs beyond it held


def bed_pair_gaps(radii_m: np.ndarray, position_m: np.ndarray, within_m: float) -> np.ndarray:
    """Full surface gaps of the bed's pairs closer than ``within_m`` (negative: overlapping)."""
    i, j = candidate_pairs(position_m, radii_m, within_m)
    return np.linalg.norm(position_m[i] - position_m[j], axis=1) - radii_m[i] - radii_m[j]


def suction_of(m) -> tuple[float, str]:
    """tau_DEM,eq (kPa) of a [moisture] section of the suction or hybrid model, and where it came
    from: given, or Model II from the soil's composition (report 6.2, eq. 18)."""
    if m.tau_kpa > 0.0:
        return m.tau_kpa, "given"
    tau = m.suction_scale * suction_kpa(m.moisture_volumetric, 100.0 - m.silt_pct - m.clay_pct, m.silt_pct,
                                        m.clay_pct, m.organic_pct, m.bulk_density_g_cm3)
    return tau, (f"Model II: w_v {m.moisture_volumetric:.4g}, silt {m.silt_pct:g} %, clay {m.clay_pct:g} %, "
                 f"rho_b {m.bulk_density_g_cm3:g} g/cm3, x {m.suction_scale:g}")


def pair_moisture(m, radii_m: np.ndarray, bed=None, solid_density_kg_m3: float = 2650.0) -> PairMoisture | None:
    """pair granlab/hill's moisture for a [moisture] section (config.MoistureSection); ``radii_m``
    are the particles' radii, ``bed()`` gives (radii, positions) of the dropped bed for Model I,
    whose water is w_g times the solids' mass at ``solid_density_kg_m3`` (particle.density_kg_m3).
    None when the stage is dry. With ``bridges = "contact"`` a pair attracts only once it has
    touched, until its gap passes the reach (PFC3D's moisture contacts, report 9.5.1)."""
    form = moisture_form(m, radii_m, bed, solid_density_kg_m3)
    if form is None:
        return None
    if m.friction_force == "elastic":
        form = dataclasses.replace(form, args=form.args + " coulomb elastic",
                                   note=form.note + "; Coulomb limit on the elastic contact force")
    if m.bridges == "reach":
        return form
    return dataclasses.replace(form, args=form.args + " bridges contact", held=True,
                               note=form.note + "; bridges formed on contact, held to rupture")


def moisture_form(m, radii_m: np.ndarray, bed=None, solid_density_kg_m3: float = 2650.0) -> PairMoisture | None:
    """The moisture form of the model and its parameters (report Chapters 5-7)."""
    rmax = float(np.max(radii_m))
    if m.model == "none":
        return None
    if m.model == "exponential":
        rm = m.rm_m or volume_averaged_radius(radii_m)
        return PairMoisture(f"exponential {m.fmax_n!r} {rm!r} {m.scr_m!r}", 2.0 * m.scr_m, None,
                            f"PFC exponential form: Fmax {m.fmax_n:.6g} N, Rm {rm:.6g} m, Scr {m.scr_m:.6g} m")
    if m.model in ("suction", "hybrid"):
        tau, how = suction_of(m)
        friction = (m.friction_fines or None) if m.model == "hybrid" else None
        return PairMoisture(f"suction {tau * 1e3!r}", rmax, friction, f"tau_DEM,eq {tau:.6g} kPa ({how})")
    # liquid bridge (Model I)
    if m.bridge_volume_m3 > 0.0:
        volume, how = m.bridge_volume_m3, "given"
    else:
        radii, position = bed()
        gaps = bed_pair_gaps(radii, position, 2.0 * rmax)
        b = model_one(m.moisture_gravimetric, radii, gaps, m.surface_tension_n_m, solid_density_kg_m3,
                      theta=m.contact_angle_rad, count=m.bridge_count)
        volume = b.volume_m3
        shares = "" if m.bridge_count == "pairs" else f" counted at both ends ({2 * b.bridges} shares)"
        how = (f"Model I: w_g {m.moisture_gravimetric:.4g} shared by {b.bridges} near pairs of the dropped "
               f"bed{shares}")
    reach = rupture_gap(volume, m.contact_angle_rad)
    if m.bridge_law == "exponential":
        # as the report's PFC macros: Fmax of the bridge at contact for the volume-averaged
        # radius, Scr = half the rupture gap, decay length Rm (DESIGN 2)
        rm = volume_averaged_radius(radii_m)
        fmax = bridge_force(0.0, rm, rm, volume, m.contact_angle_rad, m.surface_tension_n_m)
        return PairMoisture(f"exponential {fmax!r} {rm!r} {0.5 * reach!r}", reach, None,
                            f"liquid bridge as the PFC exponential form: Fmax {fmax:.6g} N, Scr {0.5 * reach:.6g} m, "
                            f"Rm {rm:.6g} m (V {volume:.6g} m3, gamma {m.surface_tension_n_m:g} N/m; {how})")
    return PairMoisture(f"bridge {volume!r} {m.contact_angle_rad!r} {m.surface_tension_n_m!r}", reach, None,
                        f"toroidal liquid bridge V {volume:.6g} m3, gamma {m.surface_tension_n_m:g} N/m ({how})")
