"""The cross-checks' tables, CSV files and plot."""

from __future__ import annotations

import csv
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from granlab.config.chain import ChainConfig
from granlab.figures import pyplot, save_png
from granlab.studies.crosscheck.scenes import BedState, CapillaryComparison, LoadedBody, LoadedState, Row


def write_csv(rows: list[Row], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scene", "observable", "dt_s", "analytic", "lammps", "kernel", "kernel_lammps_rules",
                    "kernel_vs_analytic", "lammps_vs_kernel", "lammps_vs_kernel_lammps_rules", "lammps_wall_s",
                    "kernel_wall_s", "liggghts", "liggghts_vs_kernel", "liggghts_wall_s"])
        for r in rows:
            w.writerow([r.scene, r.observable, r.dt_s, r.analytic, r.lammps, r.kernel, r.kernel_lammps_rules,
                        r.kernel_vs_analytic, r.lammps_vs_kernel, r.lammps_vs_kernel_lammps_rules, r.lammps_s,
                        r.kernel_s, r.liggghts, r.liggghts_vs_kernel, r.liggghts_s])


def table(rows: list[Row]) -> str:
    lig = any(not math.isnan(r.liggghts) for r in rows)
    head = (f"{'scene':28s} {'observable':20s} {'dt us':>6s} {'analytic':>12s} {'LAMMPS':>12s} {'kernel':>12s} "
            f"{'K/A-1':>9s} {'L/K-1':>9s} {'L/K*-1':>9s} {'L s':>6s} {'K s':>6s}"
            + (f" {'LIGGGHTS':>12s} {'G/K-1':>9s} {'G s':>6s}" if lig else ""))
    lines = [head]
    for r in rows:
        lines.append(f"{r.scene:28s} {r.observable:20s} {r.dt_s * 1e6:6.2f} {r.analytic:12.6g} {r.lammps:12.6g} "
                     f"{r.kernel:12.6g} {r.kernel_vs_analytic:9.2e} {r.lammps_vs_kernel:9.2e} "
                     f"{r.lammps_vs_kernel_lammps_rules:9.2e} {r.lammps_s:6.2f} {r.kernel_s:6.2f}"
                     + (f" {r.liggghts:12.6g} {r.liggghts_vs_kernel:9.2e} {r.liggghts_s:6.2f}" if lig else ""))
    lines.append("K/A: kernel against analytic; L/K: LAMMPS against the kernel (memo law); L/K*: against the kernel "
                 "with LAMMPS's sliding rule and lever arms" + ("; G/K: LIGGGHTS against the kernel" if lig else ""))
    return "\n".join(lines)


def plot(rows: list[Row], path: Path) -> bool:
    """Relative error against dt per observable (PNG)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    keys = sorted({(r.scene, r.observable) for r in rows})
    for scene, obs in keys:
        sel = [r for r in rows if (r.scene, r.observable) == (scene, obs)]
        dts = [r.dt_s * 1e6 for r in sel]
        err = [abs(r.lammps_vs_kernel) + 1e-16 for r in sel]
        ax.loglog(dts, err, marker="o", label=f"{scene}: {obs}")
    ax.set_xlabel("dt (us)")
    ax.set_ylabel("|LAMMPS / kernel - 1|")
    ax.legend(fontsize=5)
    fig.tight_layout()
    save_png(fig, path, dpi=120)
    return True


def rows_as_dicts(rows: list[Row]) -> list[dict]:
    return [dict(asdict(r), kernel_vs_analytic=r.kernel_vs_analytic, lammps_vs_kernel=r.lammps_vs_kernel)
            for r in rows]


def spread_line(label: str, beds: list[BedState]) -> str:
    """Largest minus smallest of each measure, relative to their mean."""
    def rel(f):
        v = np.array([getattr(b, f) for b in beds])
        return (v.max() - v.min()) / v.mean()
    return f"{label}: " + ", ".join(f"{f} {rel(f):.2%}" for f in ("mean_z_m", "fill_height_m", "solid_fraction"))


def bed_table(beds: dict[str, BedState], seconds: float, cfg: ChainConfig, seeds: list[BedState] = ()) -> str:
    lines = [f"small bed settling ({cfg.mixture.count} particles, cylinder radius {cfg.container.radius_m:g} m, "
             f"{seconds:g} s from the same suspended packing)",
             f"{'engine':10s} {'mean z (m)':>12s} {'fill (m)':>10s} {'solid fr.':>10s} {'max v (m/s)':>11s} "
             f"{'wall s':>7s} {'ms/step':>8s}"]
    for name, b in beds.items():
        lines.append(f"{name:10s} {b.mean_z_m:12.6g} {b.fill_height_m:10.5g} {b.solid_fraction:10.4f} "
                     f"{b.max_speed_m_s:11.3g} {b.wall_s:7.1f} {b.ms_per_step:8.4f}")
    a = beds["lammps"]
    for name, label in (("liggghts", "LIGGGHTS"), ("kernel", "kernel")):
        if name in beds:
            lines.append(f"{label} / LAMMPS - 1: " + ", ".join(
                f"{f} {getattr(beds[name], f) / getattr(a, f) - 1.0:+.2%}"
                for f in ("mean_z_m", "fill_height_m", "solid_fraction")))
    if len(beds) > 1:
        lines.append(spread_line(f"spread over the {len(beds)} engines", list(beds.values())))
    if seeds:
        lines.append(spread_line(f"spread over {len(seeds) + 1} seeds on LAMMPS", [a, *seeds]))
    return "\n".join(lines)


def write_bed_csv(beds: dict[str, BedState], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["engine", "mean_z_m", "fill_height_m", "solid_fraction", "max_speed_m_s", "wall_s", "steps"])
        for name, b in beds.items():
            w.writerow([name, b.mean_z_m, b.fill_height_m, b.solid_fraction, b.max_speed_m_s, b.wall_s, b.steps])


def loaded_table(states: dict[str, LoadedState], body: LoadedBody) -> str:
    what = (f"plate loaded on the small bed (radius {body.dims[0]:g} m" if body.kind == "disc" else
            f"cone-rod, one blow on the small bed (rod radius {body.dims[0]:g} m, apex {body.dims[1]:g} deg")
    lines = [f"{what}, {body.mass_kg:g} kg, {body.peak_n:g} N in {body.rise_s:g} + {body.fall_s:g} s, "
             f"{body.seconds:g} s in all)",
             f"{'engine':20s} {'peak sink (um)':>15s} {'final sink (um)':>16s} {'wall s':>7s}"]
    for name, p in states.items():
        lines.append(f"{name:20s} {p.peak_sink_um:15.4g} {p.final_sink_um:16.4g} {p.wall_s:7.1f}")
    a = states["lammps"]
    for name, b in states.items():
        if name != "lammps":
            lines.append(f"{name} / LAMMPS - 1: peak {b.peak_sink_um / a.peak_sink_um - 1.0:+.2%}, "
                         f"final {b.final_sink_um / a.final_sink_um - 1.0:+.2%}")
    return "\n".join(lines)


def write_loaded_csv(states: dict[str, LoadedState], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["engine", "peak_sink_um", "final_sink_um", "wall_s"])
        for name, p in states.items():
            w.writerow([name, p.peak_sink_um, p.final_sink_um, p.wall_s])


def capillary_table(c: CapillaryComparison, points: int = 8) -> str:
    lines = ["liquid bridge pulled apart: LIGGGHTS easo/capillary/viscous (Soulie fit) against granlab Model I "
             "(toroidal bridge)",
             f"{'gap (mm)':>9s} {'LIGGGHTS (N)':>13s} {'Model I (N)':>12s} {'ratio':>7s}"]
    inside = np.nonzero(c.liggghts_n > 0.0)[0]
    for k in inside[np.linspace(0, len(inside) - 1, points).astype(int)] if len(inside) else []:
        ratio = c.liggghts_n[k] / c.model_one_n[k] if c.model_one_n[k] else math.nan
        lines.append(f"{1e3 * c.gap_m[k]:9.3f} {c.liggghts_n[k]:13.5g} {c.model_one_n[k]:12.5g} {ratio:7.3f}")
    lines.append(f"rupture gap: LIGGGHTS {1e3 * c.rupture_liggghts_m:.3f} mm (first sample without force), "
                 f"Model I {1e3 * c.rupture_model_one_m:.3f} mm (Lian et al.)")
    return "\n".join(lines)


def write_capillary_csv(c: CapillaryComparison, path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["gap_m", "liggghts_n", "model_one_n"])
        w.writerows(zip(c.gap_m.tolist(), c.liggghts_n.tolist(), c.model_one_n.tolist()))
