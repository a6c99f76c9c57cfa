"""granlab compare: a run's results over its complete copies (--replicas) beside another run's, or
beside the report's two codes (Tables 13 and 14), each difference judged against the chaos floor
(studies/floor.py). Read-only: it reads the runs' summary.json files."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from granlab.errors import ConfigError
from granlab.run.status import replica_status, run_status, settled
from granlab.rundir import read_json
from granlab.studies.floor import Sample, difference, nearer
from granlab.studies.published import TABLES, Table
from granlab.studies.replicas import flat_results

HEADLINE = {"lwd": ("fill_height_m", "solid_fraction.after_compaction", "solid_fraction.after_plate", "delta_um",
                    "e_lwd_mpa", "impacts"),
            "dcp": ("fill_height_m", "solid_fraction.after_compaction", "initial_penetration_mm", "dpi_mm")}
DEFAULT_TABLE = {"lwd": "13", "dcp": "14"}


def run_samples(rundir: Path) -> tuple[str, dict[str, Sample]]:
    """The run's test and each result over the run and its settled copies (run/status.settled)."""
    test, stages, summary = run_status(rundir)
    summaries = [summary] if summary and settled(stages) else []
    for name, states in replica_status(rundir, test):
        copy = rundir / "replicas" / name / "summary.json"
        if settled(states) and copy.exists():
            summaries.append(read_json(copy))
    if not summaries:
        raise ConfigError(f"{rundir}: no complete results yet; 'granlab status --run {rundir}' shows where it stands")
    flats = [flat_results(s) for s in summaries]
    keys = dict.fromkeys(k for f in flats for k in f)
    return test, {k: Sample(tuple(f[k] for f in flats if k in f)) for k in keys}


@dataclass(frozen=True)
class Comparison:
    """A comparison as a table: its title, column heads and rows of text."""

    title: str
    head: list[str]
    rows: list[list[str]]

    def markdown(self) -> list[str]:
        return ([self.title, "", "| " + " | ".join(self.head) + " |", "|" + "---|" * len(self.head)]
                + ["| " + " | ".join(r) + " |" for r in self.rows])


def runs_table(a: Path, b: Path, every: bool = False) -> Comparison:
    """Two runs' results side by side, B - A, and whether it is beyond the floor."""
    (test_a, sa), (test_b, sb) = run_samples(a), run_samples(b)
    if test_a != test_b:
        raise ConfigError(f"{a} is an {test_a.upper()} run and {b} a {test_b.upper()} run: compare runs of one test")
    keys = [k for k in (sa if every else HEADLINE[test_a]) if k in sa and k in sb]
    rows = [[k, sa[k].text(), sb[k].text(), f"{sb[k].mean - sa[k].mean:+.3g}", difference(sa[k], sb[k]).text()]
            for k in keys]
    return Comparison(f"A = {a}, B = {b}", ["result", "A", "B", "B - A", "the floor"], rows)


def column_of(rundir: Path, table: Table) -> str:
    """The table's column for a run: dry when the run has no moisture model; otherwise --column."""
    model = read_json(rundir / "config.json")["data"].get("moisture", {}).get("model", "none")
    if model != "none":
        raise ConfigError(f"{rundir} has moisture model {model!r}: say which column of {table.name} it stands "
                          f"for with --column ({', '.join(table.columns)})")
    return "dry"


def published_table(rundir: Path, table_name: str | None = None, column: str | None = None) -> Comparison:
    """A run beside the report's two codes, quantity by quantity: which it is nearer to as a ratio,
    and whether that is beyond the floor."""
    test, samples = run_samples(rundir)
    table = TABLES[table_name or DEFAULT_TABLE[test]]
    if table.test != test:
        raise ConfigError(f"{table.name} is the {table.test.upper()} test's and {rundir} an {test.upper()} run: "
                          f"give --table {DEFAULT_TABLE[test]}")
    column = column or column_of(rundir, table)
    if column not in table.columns:
        raise ConfigError(f"--column {column!r}: {table.name} has the columns {', '.join(table.columns)}")
    codes = table.values(column)
    rows = []
    for q in table.quantities:
        if q.key not in samples:
            continue
        mine = Sample(tuple(v / q.scale for v in samples[q.key].values))
        theirs = {code: v / q.scale for code, v in codes[q.key].items()}
        rows.append([q.label, mine.text()] + [f"{v:g}" for v in theirs.values()] + [nearer(mine, theirs).text()])
    title = (f"{rundir} beside report {table.name} ({column}; nearer: as a ratio; the floor: the mean "
             "against the two codes' geometric midpoint)")
    return Comparison(title, ["quantity", "granlab", *next(iter(codes.values())).keys(), "nearer"], rows)
