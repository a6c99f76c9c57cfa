"""The LIGGGHTS engine boundary (Debian's LIGGGHTS-PUBLIC 3.8.0, /usr/bin/liggghts): find the
binary, run a deck in a directory, fail with LIGGGHTS's error line; and the mapping of granlab's
contact law onto LIGGGHTS's `pair gran model hertz tangential history`.

Contact law in LIGGGHTS-PUBLIC 3.8 (normal_model_hertz.h): Fn = 4/3 Y* sqrt(R* d) d -
gamma_n vn, gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 Y* sqrt(R* d), beta =
ln e / sqrt(ln^2 e + pi^2); tangential spring k_t = 8 G* sqrt(R* d), damping gamma_t = -2
sqrt(5/6) beta sqrt(S_t m*), S_t = k_t. The report's law (DESIGN 2, Appendix A) has g_n =
alpha sqrt(m* k_n) d^(1/4), k_n = 4/3 Y* sqrt(R*): the two normal laws are the same when
alpha = sqrt(5) |beta| (restitution_for_alpha); the tangential damping is then sqrt(2/3) of the
report's (tangential_damping_ratio). Y*, G*, R*, m* as DESIGN 2.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
from functools import cache
from pathlib import Path

from .errors import EngineMissing, LammpsRunError

BINARY_ENV = "GRANLAB_LIGGGHTS"
DONE = "granlab: scene complete"


def binary() -> Path:
    """The liggghts executable: $GRANLAB_LIGGGHTS, else 'liggghts' on the PATH."""
    found = os.environ.get(BINARY_ENV) or shutil.which("liggghts")
    if not found or not Path(found).exists():
        raise EngineMissing("LIGGGHTS is not installed: install Debian's package (apt-get install liggghts) "
                            f"or set {BINARY_ENV} to the liggghts executable")
    return Path(found)


def available() -> bool:
    try:
        binary()
    except EngineMissing:
        return False
    return True


@cache
def version() -> str:
    out = subprocess.run([str(binary()), "-h"], capture_output=True, text=True, check=False).stdout
    m = re.search(r"LIGGGHTS \(Version ([^,)]+)", out)
    return m.group(1).strip() if m else "unknown"


def error_line(text: str) -> str:
    for line in text.splitlines():
        if line.startswith("ERROR"):
            return line.strip()
    return ""


def run_deck(name: str, workdir: Path, deck: str, done: str = DONE) -> None:
    """Run workdir/deck with workdir as the current directory (argument list, no shell)."""
    log = workdir / "log.liggghts"
    proc = subprocess.run([str(binary()), "-in", deck, "-log", log.name, "-echo", "none", "-screen", "none"],
                          cwd=workdir, capture_output=True, text=True, check=False)
    text = log.read_text(errors="replace") if log.exists() else ""
    if proc.returncode != 0 or done not in text:
        msg = error_line(text) or error_line(proc.stdout) or (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise LammpsRunError(name, f"{msg} (exit code {proc.returncode})", str(log), engine="LIGGGHTS")


def material_tables(cfg, classes: int, alpha: float) -> dict[str, list[float]]:
    """property/global values for `classes` granite atom types and one steel type after them
    (the walls' material): per type E and nu, per pair of types e (from alpha) and friction."""
    p, w = cfg.particle.material(), cfg.wall.material()
    e = restitution_for_alpha(alpha)
    mu_pp, mu_pw = cfg.contact.friction_particle, cfg.contact.friction_wall
    n = classes + 1
    return {"youngs": [p.youngs_modulus_pa] * classes + [w.youngs_modulus_pa],
            "poisson": [p.poisson_ratio] * classes + [w.poisson_ratio],
            "restitution": [e] * n * n,
            "friction": [mu_pw if classes in (i, j) else mu_pp for i in range(n) for j in range(n)]}


def restitution_for_alpha(alpha: float) -> float:
    """The coefficientRestitution that gives LIGGGHTS's Hertz damping the report's alpha (module
    docstring: alpha = sqrt(5) |beta|, beta = ln e / sqrt(ln^2 e + pi^2))."""
    if alpha <= 0.0:
        return 1.0
    beta = alpha / math.sqrt(5.0)
    if beta >= 1.0:
        raise ValueError(f"damping alpha {alpha} is beyond LIGGGHTS's range (alpha < sqrt(5))")
    return math.exp(-math.pi * beta / math.sqrt(1.0 - beta * beta))


def alpha_for_restitution(e: float) -> float:
    ln_e = math.log(e)
    return math.sqrt(5.0) * abs(ln_e) / math.sqrt(ln_e * ln_e + math.pi * math.pi)


def tangential_damping_ratio() -> float:
    """LIGGGHTS's tangential damping over the report's g_t = alpha sqrt(m* k_t), at matched normal
    damping: 2 sqrt(5/6) / sqrt(5) = sqrt(2/3)."""
    return 2.0 * math.sqrt(5.0 / 6.0) / math.sqrt(5.0)
