"""Contact-law parameters (report Appendix A, memo Appendix D, DESIGN 2) and
their mapping onto LAMMPS pair granular / fix wall/gran inputs.

All quantities SI. The report's law per contact with overlap d:
  Fn = kn d^(3/2) + gn d^(1/4) d',  kn = 4/3 sqrt(Reff) Eeff, gn = alpha sqrt(meff kn)
  Ft = -kt d^(1/2) xi - gt d^(1/4) vt, kt = 8 sqrt(Reff) Geff, gt = alpha sqrt(meff kt)

LAMMPS 22 Jul 2025 mapping (its pair granular and fix wall/gran, checked against the reference
kernel in tests/test_contact_law.py):
  * pair_coeff I J granular hertz/material E e nu: for an explicit I J line
    E_eff = E / (2 (1 - nu^2)) from that line's own E and nu, so we write
    E_line = 2 (1 - nu_line^2) Eeff_report for every pair of types.
  * damping coeff_restitution: alpha = -sqrt(5) ln e / sqrt(pi^2 + ln^2 e),
    force alpha sqrt(meff kn) d^(1/4) d' -- the report's form; we invert it
    exactly for alpha (e = 0.906290 for alpha = 0.07).
  * tangential mindlin NULL x_gammat mu: kt = 8 G_eff with G_eff derived by
    LAMMPS from E_line, nu_line as E_line / (4 (2 - nu)(1 + nu)); x_gammat
    scales the normal damping prefactor, so gt/gn = sqrt(kt/kn) needs
    x_gammat = sqrt(kt/kn) = sqrt(6 Geff / Eeff).
    Caveat: with NULL, LAMMPS derives G_eff from the line's E and nu; for the
    report's Geff we pass kt explicitly instead of NULL (no mixing pitfall).
  * walls use only the fix's own E and nu: E_fix = 2 (1 - nu_fix^2) Eeff_pw.
Convention differences kept on purpose (LAMMPS pair granular, not the memo):
the Coulomb cap is on the total tangential force after which the spring is
rescaled (the memo resets the spring to the limit in the trial direction);
the friction limit uses |Fn elastic + damping| (memo: 0 in tension).
granlab's own body fix (lid, plate) implements the memo rule exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """An elastic solid: Young's modulus (Pa), Poisson ratio, density (kg/m3)."""

    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float

    @property
    def shear_modulus_pa(self) -> float:
        # isotropic elasticity: G = E / (2 (1 + nu))
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))


def effective_modulus(a: Material, b: Material) -> float:
    """Eeff, memo eq. 15: 1/Eeff = (1-nu1^2)/E1 + (1-nu2^2)/E2."""
    return 1.0 / (
        (1.0 - a.poisson_ratio**2) / a.youngs_modulus_pa
        + (1.0 - b.poisson_ratio**2) / b.youngs_modulus_pa
    )


def effective_shear_modulus(a: Material, b: Material) -> float:
    """Geff, memo eq. 15: 1/Geff = 2(1+nu1)(2-nu1)/E1 + 2(1+nu2)(2-nu2)/E2."""

    def term(m: Material) -> float:
        nu = m.poisson_ratio
        return 2.0 * (1.0 + nu) * (2.0 - nu) / m.youngs_modulus_pa

    return 1.0 / (term(a) + term(b))


def effective(x1: float, x2: float | None) -> float:
    """Series combination 1/x = 1/x1 + 1/x2 (memo eq. 15-16); None = wall (infinite)."""
    return x1 if x2 is None else 1.0 / (1.0 / x1 + 1.0 / x2)


@dataclass(frozen=True)
class HillCoefficients:
    """kn, kt (N/m^1.5) and gn, gt (kg m^-1/4 s^-1) of one contact, memo eqs. 14, 16."""

    kn: float
    kt: float
    gn: float
    gt: float


def hill_coefficients(eeff: float, geff: float, reff: float, meff: float, alpha: float) -> HillCoefficients:
    """Memo eqs. 14 and 16."""
    kn = 4.0 / 3.0 * math.sqrt(reff) * eeff
    kt = 8.0 * math.sqrt(reff) * geff
    return HillCoefficients(kn, kt, alpha * math.sqrt(meff * kn), alpha * math.sqrt(meff * kt))


def hill_normal_force(c: HillCoefficients, overlap: float, overlap_rate: float) -> float:
    """Fn = kn d^(3/2) + gn d^(1/4) d' (DESIGN 2), 0 without overlap."""
    if overlap <= 0.0:
        return 0.0
    return c.kn * overlap**1.5 + c.gn * overlap**0.25 * overlap_rate


def sphere_mass(radius: float, density: float) -> float:
    return density * 4.0 / 3.0 * math.pi * radius**3


def restitution_for_alpha(alpha: float) -> float:
    """e for LAMMPS 'damping coeff_restitution' that gives the report's alpha.

    Inverts alpha = -sqrt(5) ln e / sqrt(pi^2 + ln^2 e) (LAMMPS's pair granular, damping coeff_restitution):
    ln e = -alpha pi / sqrt(5 - alpha^2).
    """
    if not 0.0 <= alpha < math.sqrt(5.0):
        raise ValueError(f"alpha must be in [0, sqrt(5)), got {alpha}")
    return math.exp(-alpha * math.pi / math.sqrt(5.0 - alpha**2))


def alpha_for_restitution(e: float) -> float:
    """The LAMMPS coeff_restitution relation, alpha(e) (LAMMPS's pair granular)."""
    ln_e = math.log(e)
    return -math.sqrt(5.0) * ln_e / math.sqrt(math.pi**2 + ln_e**2)


@dataclass(frozen=True)
class LammpsGranularCoeffs:
    """Arguments of one 'hertz/material E e nu tangential mindlin kt x_gammat mu'."""

    e_line: float          # E written on the line, so that LAMMPS's Eeff is the report's
    restitution: float     # coeff_restitution input giving the report's alpha
    nu_line: float
    kt_line: float         # LAMMPS mindlin k_t (8 Geff) written explicitly
    x_gammat: float        # gt / gn = sqrt(kt / kn)
    friction: float

    def pair_args(self) -> str:
        return (
            f"hertz/material {self.e_line:.10g} {self.restitution:.15g} {self.nu_line:.10g} "
            f"damping coeff_restitution tangential mindlin {self.kt_line:.10g} "
            f"{self.x_gammat:.10g} {self.friction:.10g}"
        )


def with_tangential_model(text: str, model: str) -> str:
    """The same pair granular / wall/gran arguments with another of LAMMPS's Mindlin springs:
    'mindlin' (ours) is the total form F_t = -k_t(delta) xi of the accumulated displacement xi,
    'mindlin/force' the incremental one dF_t = -k_t(delta) dxi (LAMMPS pair granular manual), the
    form of LIGGGHTS's 'tangential history' (engines/liggghts.py)."""
    return text.replace("tangential mindlin ", f"tangential {model} ")


def lammps_coeffs(a: Material, b: Material, alpha: float, friction: float) -> LammpsGranularCoeffs:
    """Map the report's pair (a, b) onto LAMMPS inputs (module docstring)."""
    eeff = effective_modulus(a, b)
    geff = effective_shear_modulus(a, b)
    nu_line = a.poisson_ratio if a == b else math.sqrt(a.poisson_ratio * b.poisson_ratio)
    return LammpsGranularCoeffs(
        e_line=2.0 * (1.0 - nu_line**2) * eeff,
        restitution=restitution_for_alpha(alpha),
        nu_line=nu_line,
        kt_line=8.0 * geff,
        x_gammat=math.sqrt(6.0 * geff / eeff),
        friction=friction,
    )
