"""Plots of a run and of a sweep (PNG, headless matplotlib), as the report draws them:
compaction (Figs. 18, 27), plate placement, the load (Fig. 20), DCP penetration with the blows
marked (Fig. 29); for sweeps Delta / E_LWD / DPI against tau and mu (Figs. 57, 58, 62) and the
translated results against the field targets (Figs. 65, 69)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_png(fig, out: Path, dpi: int = 110) -> Path:
    """Write a figure atomically (temporary file, then rename) and close it."""
    tmp = out.with_name(f".{out.name}.tmp")
    fig.savefig(tmp, dpi=dpi, format="png")
    pyplot().close(fig)
    os.replace(tmp, out)
    return out


@dataclass(frozen=True)
class Curve:
    column: str
    label: str
    scale: float = 1.0      # to the plotted unit
    right: bool = False     # on the right-hand axis


@dataclass(frozen=True)
class RunPlot:
    stage: str
    name: str               # PNG file name (without .png)
    title: str
    curves: tuple[Curve, ...]
    marks: str = "impact"   # what a new phase is called (vertical lines)


RUN_PLOTS = {
    "lwd": (
        RunPlot("lwd-compact", "compaction", "Compaction by the lid (report Fig. 18)",
                (Curve("body_z_m", "lid base z (mm)", 1e3), Curve("solid_fraction", "solid fraction", right=True))),
        RunPlot("lwd-plate", "plate", "Plate placement",
                (Curve("body_z_m", "plate base z (mm)", 1e3), Curve("body_vz_m_s", "plate velocity (m/s)", right=True)),
                marks=""),
        RunPlot("lwd-load", "load", "LWD load (report Fig. 20)",
                (Curve("load_n", "applied force (N)"), Curve("deflection_um", "plate deflection (um)", right=True))),
    ),
    "dcp": (
        RunPlot("dcp-compact", "compaction", "Compaction by the surcharge (report Fig. 27)",
                (Curve("surcharge_z_m", "surcharge base z (mm)", 1e3),
                 Curve("solid_fraction", "solid fraction", right=True))),
        RunPlot("dcp-cone", "cone", "Cone-rod placement",
                (Curve("penetration_mm", "penetration (mm)"), Curve("cone_vz_m_s", "cone velocity (m/s)", right=True)),
                marks=""),
        RunPlot("dcp-load", "penetration", "DCP penetration, blows marked (report Fig. 29)",
                (Curve("penetration_mm", "penetration (mm)"), Curve("load_n", "applied force (kN)", 1e-3, right=True)),
                marks="blow"),
    ),
}


def phase_starts(df: pd.DataFrame) -> list[float]:
    change = df["phase"].to_numpy()
    return [float(df["time_s"].iloc[i]) for i in np.flatnonzero(np.diff(change)) + 1] + [float(df["time_s"].iloc[0])]


def draw_run_plot(spec: RunPlot, df: pd.DataFrame, out: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    axes = {False: ax, True: ax.twinx() if any(c.right for c in spec.curves) else ax}
    t = df["time_s"].to_numpy()
    for colour, c in zip(("tab:blue", "tab:red", "tab:green"), spec.curves):
        axes[c.right].plot(t, df[c.column].to_numpy() * c.scale, color=colour, lw=1.0, label=c.label)
        axes[c.right].set_ylabel(c.label, color=colour)
    if spec.marks:
        for i, t0 in enumerate(sorted(phase_starts(df)), 1):
            ax.axvline(t0, color="0.6", lw=0.6, ls=":")
            ax.annotate(f"{spec.marks} {i}", (t0, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                        rotation=90, va="top", ha="right", color="0.4")
    ax.set_xlabel("time (s)")
    ax.set_title(spec.title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, out)


def run_plots(rundir: Path, test: str, out_dir: Path | None = None) -> list[Path]:
    """Every plot of the run's complete stages (out_dir defaults to RUN/plots)."""
    from .outputs import parse_history
    from .runs import complete_manifests
    out_dir = out_dir or rundir / "plots"
    out_dir.mkdir(parents=True, exist_ok=True)
    done = complete_manifests(rundir, test)
    made = []
    for spec in RUN_PLOTS[test]:
        if spec.stage in done:
            made.append(draw_run_plot(spec, parse_history(rundir / spec.stage, test), out_dir / f"{spec.name}.png"))
    return made


SWEEP_OBSERVABLES = {"lwd": (("delta_um", "Delta_DEM (um)"), ("e_lwd_mpa", "E_LWD (MPa)")),
                     "dcp": (("dpi_mm", "DPI_DEM (mm/blow)"),)}


def sweep_plots(table: pd.DataFrame, test: str, out_dir: Path, maps=None, scale=None) -> list[Path]:
    """Sweep results against tau (one line per mu) and against mu (one line per tau), report
    Figs. 57, 58, 62; and translated to the field against the targets, Figs. 65, 69."""
    from . import translation as tr
    plt = pyplot()
    done = table[table["complete"]].dropna(subset=["mu", "tau_kpa"]) if len(table) else table
    made = []
    for col, label in SWEEP_OBSERVABLES[test]:
        if col not in done or done.empty:
            continue
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 3.6), sharey=True)
        for mu, grp in done.groupby("mu"):
            g = grp.sort_values("tau_kpa")
            a1.plot(g["tau_kpa"], g[col], "o-", label=f"mu = {mu:g}")
        for tau, grp in done.groupby("tau_kpa"):
            g = grp.sort_values("mu")
            a2.plot(g["mu"], g[col], "s-", label=f"tau = {tau:g} kPa")
        a1.set_xlabel("model suction tau_DEM,eq (kPa), moisture rising to the left")
        a1.invert_xaxis()
        a2.set_xlabel("friction mu, fines rising to the left")
        a2.invert_xaxis()
        a1.set_ylabel(label)
        for a in (a1, a2):
            a.legend(fontsize=7)
        fig.suptitle(f"{test.upper()} sweep: {label} (report Figs. {'57, 58' if test == 'lwd' else '62'})", fontsize=10)
        fig.tight_layout()
        made.append(save_png(fig, out_dir / f"sweep_{col}.png"))
    col = SWEEP_OBSERVABLES[test][0][0]
    if col in done and not done.empty:
        maps, scale = maps or tr.MAPS[test], scale or tr.SCALE[test]
        fig, ax = plt.subplots(figsize=(6.4, 3.8))
        w_line = np.linspace(5.0, 11.0, 50)
        for (mu, grp), colour in zip(done.groupby("mu"), ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")):
            g = grp.sort_values("tau_kpa")
            gn = maps.gn(mu)
            ax.plot([maps.w(t) for t in g["tau_kpa"]], [scale(v) for v in g[col]], "o", color=colour,
                    label=f"model, mu {mu:g} -> GN {gn:.2f}")
            ax.plot(w_line, [tr.FIELD[test](gn, w) for w in w_line], "--", color=colour, lw=0.8,
                    label=f"field target, GN {gn:.2f}")
        ax.set_xlabel("gravimetric moisture w (%)")
        ax.set_ylabel("Delta (um)" if test == "lwd" else "DPI (mm/blow)")
        ax.set_title(f"Translated to the field (report Fig. {'65' if test == 'lwd' else '69'})", fontsize=10)
        ax.legend(fontsize=6)
        fig.tight_layout()
        made.append(save_png(fig, out_dir / "sweep_translated.png"))
    return made
