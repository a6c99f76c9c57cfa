"""`granlab report DIR`: one self-contained HTML page for a run or a sweep (inputs, summary
numbers, plots, versions, warnings). Images are embedded as data URIs so that the page can be
mailed or archived alone; a line at the top says whether every image loaded."""

from __future__ import annotations

import base64
import html
import json
import platform
import time
from pathlib import Path

import pandas as pd

from granlab import __version__
from granlab.engines import lammps
from granlab.errors import ConfigError
from granlab.outputs.tables import headline
from granlab.physics.translation import Maps, Scale
from granlab.report import plots
from granlab.run.status import run_status
from granlab.rundir import atomic_write_text, read_json
from granlab.studies import compare, trends
from granlab.studies.flow import load_flow, summary_line, zone_rows
from granlab.studies.sweep import OBSERVABLE, fit_text, flatten

STYLE = """body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}
table{border-collapse:collapse;font-size:90%;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}
th{background:#f0f0f0}img{max-width:100%;border:1px solid #ddd;margin:4px 0}.warn{color:#a40}
figure{margin:0.8em 0}figcaption{font-size:85%;color:#555}"""

# how many of the page's images a browser could show (read by the tests from the page's DOM)
CHECK_IMAGES = """<script>window.addEventListener('load',function(){var im=document.images,ok=0;
for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0){ok++;}}
document.body.setAttribute('data-images',ok+'/'+im.length);});</script>"""


def esc(x) -> str:
    return html.escape(str(x))


def image(path: Path, caption: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{esc(caption)}">'
            f"<figcaption>{esc(caption)}</figcaption></figure>")


def kv_table(rows: dict) -> str:
    def fmt(v):
        return f"{v:.6g}" if isinstance(v, float) else (", ".join(fmt(x) for x in v) if isinstance(v, list) else str(v))
    return "<table>" + "".join(f"<tr><th>{esc(k)}</th><td>{esc(fmt(v))}</td></tr>" for k, v in rows.items()) + "</table>"


def versions() -> dict:
    return {"granlab": __version__, "LAMMPS": lammps.lammps_version(), "Python": platform.python_version(),
            "pandas": pd.__version__, "platform": platform.platform(), "made": time.strftime("%Y-%m-%d %H:%M:%S %Z")}


def page(title: str, body: list[str]) -> str:
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{esc(title)}</title><style>{STYLE}</style>"
            f"</head><body><h1>{esc(title)}</h1>"
            + "\n".join(body) + f"\n{CHECK_IMAGES}</body></html>\n")


def warnings_html(stages) -> str:
    items = [f"<li><b>{esc(s.name)}</b>: {esc(w)}</li>" for s in stages for w in s.warnings]
    return "<ul class='warn'>" + "".join(items) + "</ul>" if items else "<p>none</p>"


def results_html(summary: dict) -> str:
    """The headline results with their units (as `granlab run` prints them)."""
    if "test" not in summary:
        return "<p>none yet</p>"
    return ("<table><tr><th>result</th><th>value</th><th>unit</th></tr>"
            + "".join(f"<tr><th>{esc(label)}</th><td>{esc(shown)}</td><td>{esc(unit)}</td></tr>"
                      for label, shown, unit in headline(summary)) + "</table>")


def table_html(head, rows) -> str:
    """A table of text cells under a header row."""
    return ("<table><tr>" + "".join(f"<th>{esc(h)}</th>" for h in head) + "</tr>"
            + "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in rows) + "</table>")


def published_html(rundir: Path) -> str:
    """The run beside the report's Table 13 or 14 with the floor's verdicts (granlab compare)."""
    try:
        cmp = compare.published_table(rundir)
    except ConfigError as exc:     # no complete results yet, or a moist run that must name its column
        return f"<p>{esc(exc)}</p>"
    return f"<p>{esc(cmp.title)}</p>" + table_html(cmp.head, cmp.rows)


def flow_html(rundir: Path) -> str:
    """Where the plate's set went over the load (granlab.physics.plate_flow)."""
    flow = load_flow(rundir)
    if flow is None:
        return "<p>no complete load with its beds (bed.dump of the plate and the load) yet</p>"
    return f"<p>{esc(summary_line(flow))}</p>" + table_html(
        ("zone", "depth below the plate's base (cm)", "particles", "mean dz (mm)", "mean dr (mm)"),
        [(side, depth, n, f"{dz:+.2f}", f"{dr:+.2f}") for side, depth, n, dz, dr in zone_rows(flow)])


def trends_html(found: list[trends.Trend]) -> str:
    """Each direction by scene and held value, paired by seed (granlab.studies.trends)."""
    return ("<p>Delta (um) at the end the report finds larger minus the other, paired by seed; a direction "
            "holds where it is the report's and beyond the seeds' scatter (paired t, 5 %).</p>"
            + table_html(trends.HEAD, trends.rows(found))
            + "<ul>" + "".join(f"<li>{esc(v)}</li>" for v in trends.verdicts(found)) + "</ul>")


def run_page(rundir: Path) -> str:
    test, stages, summary = run_status(rundir)
    rec = read_json(rundir / "config.json")
    def seconds(v: float | None, fmt: str = ".4g") -> str:
        return "" if v is None else f"{v:{fmt}}"
    rows = "".join(f"<tr><td>{esc(s.name)}</td><td>{esc(s.state)}</td><td>{s.phases_done}</td>"
                   f"<td>{seconds(s.own_s)}</td><td>{seconds(s.simulated_s)}</td><td>{seconds(s.wall_s, '.0f')}</td>"
                   f"<td>{esc(s.ends)}</td><td>{esc(s.detail)}</td></tr>" for s in stages)
    body = [f"<p>{esc(test.upper())} chain in <code>{esc(rundir.resolve())}</code>, preset {esc(rec.get('preset'))}, "
            f"seed {esc(summary.get('seed', ''))}.</p>",
            "<h2>Stages</h2><table><tr><th>stage</th><th>state</th><th>phases</th><th>simulated (s)</th>"
            f"<th>to t (s)</th><th>wall (s)</th><th>how each phase ended</th><th>detail</th></tr>{rows}</table>",
            "<h2>Results</h2>" + results_html(summary),
            "<h2>Beside the report's two codes</h2>" + published_html(rundir),
            *(["<h2>Where the plate's set went</h2>" + flow_html(rundir)] if test == "lwd" else []),
            "<details><summary>every number of summary.json</summary>"
            + kv_table(flatten(summary) | {k: v for k, v in summary.items() if isinstance(v, list)}) + "</details>",
            "<h2>Warnings</h2>" + warnings_html(stages), "<h2>Plots</h2>"]
    body += [image(p, p.stem) for p in plots.run_plots(rundir, test)]
    body += [image(rundir / s.name / "snapshot.png", f"{s.name}: cut through the axis, coloured by vertical "
                   "displacement over the stage") for s in stages if (rundir / s.name / "snapshot.png").exists()]
    body += ["<h2>Inputs</h2>"] + [f"<h3>[{esc(sec)}]</h3>" + kv_table(vals) for sec, vals in rec["data"].items()
                                   if isinstance(vals, dict)]
    body += ["<h2>Versions</h2>" + kv_table(versions() | {"recorded granlab": summary.get("granlab_version", ""),
                                                          "recorded LAMMPS": summary.get("lammps_version", ""),
                                                          "engine of the run": summary.get("engine", "LAMMPS")})]
    return page(f"granlab {test.upper()} run: {rundir.name}", body)


def sweep_page(out: Path) -> str:
    spec = read_json(out / "sweep.json")
    test = spec["test"]
    table = pd.read_csv(out / "results.csv") if (out / "results.csv").exists() else pd.DataFrame()
    fit = read_json(out / "fit.json") if (out / "fit.json").exists() else None
    maps = scale = None
    if fit:
        maps, scale = Maps(**fit["maps"]), Scale(**fit["scale"])
    varied = trends.varied_keys(out)
    made = plots.sweep_plots(table, test, out, maps, scale, trends.scene_keys(varied)) if len(table) else []
    cols = [c for c in ("member", *varied, "mu", "tau_kpa", "complete", OBSERVABLE[test], "e_lwd_mpa",
                        "fill_height_m", "solid_fraction.after_compaction") if c in table]
    body = [f"<p>{esc(test.upper())} sweep of {len(spec['members'])} members from <code>{esc(spec['source'])}</code>, "
            f"preset {esc(spec['preset'])}.</p>",
            "<h2>Grid</h2>" + kv_table({k: v for k, v in spec["grid"].items()} | {f"set {k}": v for k, v in spec["set"].items()}),
            "<h2>Results</h2>" + (table[cols].to_html(index=False, float_format=lambda v: f"{v:.5g}") if cols else "<p>none yet</p>")]
    found = trends.trends(table, varied) if OBSERVABLE[test] in table else []
    if found:
        body.append("<h2>The directions of report Figs. 57 and 58</h2>" + trends_html(found))
    if fit:
        body.append(f"<h2>Chapter 8 fit</h2><p>{esc(fit_text(fit))}</p><pre>{esc(json.dumps(fit, indent=1))}</pre>")
    body += ["<h2>Plots</h2>"] + [image(p, p.stem) for p in made]
    members = [(name, run_status(out / "members" / name)[1]) for name in spec["members"]
               if (out / "members" / name / "config.json").exists()]
    body.append("<h2>Warnings</h2>" + "".join(f"<h3>{esc(n)}</h3>{warnings_html(st)}" for n, st in members))
    body.append("<h2>Versions</h2>" + kv_table(versions()))
    return page(f"granlab {test.upper()} sweep: {out.name}", body)


def write_report(path: Path) -> Path:
    """DIR/report.html for a run directory or a sweep directory."""
    if (path / "sweep.json").exists():
        text = sweep_page(path)
    elif (path / "config.json").exists():
        text = run_page(path)
    else:
        raise ConfigError(f"{path}: neither a run directory (config.json) nor a sweep directory (sweep.json)")
    atomic_write_text(path / "report.html", text)
    return path / "report.html"
