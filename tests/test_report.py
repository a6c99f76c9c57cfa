"""granlab report: one self-contained HTML page, rendered in a real headless browser (Chromium)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess

import pytest

from conftest import granlab_cli

# GRANLAB_BROWSER: the browser to use; set empty, none (CI's pass without the optional packages)
BROWSER = os.environ.get("GRANLAB_BROWSER", shutil.which("chromium") or shutil.which("chromium-browser")) or None


def rendered_dom(page) -> str:
    if BROWSER is None:
        if os.environ.get("GRANLAB_REQUIRE_BROWSER"):
            pytest.fail("chromium is not installed (CI installs it: apt-get install chromium)")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    proc = subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=5000",
                           "--dump-dom", page.resolve().as_uri()], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def images_shown(dom: str) -> tuple[int, int]:
    m = re.search(r'<body data-images="(\d+)/(\d+)"', dom)
    assert m, "the page's image check did not run"
    return int(m.group(1)), int(m.group(2))


def test_sweep_report_renders_with_all_its_images(tiny_sweep):
    out = tiny_sweep[0]
    proc = granlab_cli("report", str(out))
    assert proc.returncode == 0, proc.stderr
    dom = rendered_dom(out / "report.html")
    shown, total = images_shown(dom)
    assert total >= 3 and shown == total
    assert "Chapter 8 fit" in dom and "m003_tau_kpa-250_friction_fines-0.4" in dom


def test_run_report_has_plots_snapshots_inputs_and_versions(tiny_sweep):
    member = next((tiny_sweep[0] / "members").iterdir())
    proc = granlab_cli("report", str(member))
    assert proc.returncode == 0, proc.stderr
    dom = rendered_dom(member / "report.html")
    shown, total = images_shown(dom)
    # compaction, plate, load, the load loops and the peaks per impact + 4 stage snapshots
    assert total == 5 + 4 and shown == total
    for text in ("LWD run", "delta_um", "[moisture]", "LAMMPS", "22 Jul 2025", "Warnings", "how each phase ended"):
        assert text in dom
    for name in ("load", "load_loops", "peaks"):
        assert (member / "plots" / f"{name}.png").exists()


def test_the_report_gives_its_results_with_units_and_each_phase_by_its_name(tiny_run, tmp_path):
    import shutil
    run = tmp_path / "run"
    shutil.copytree(tiny_run[0], run)
    assert granlab_cli("report", str(run)).returncode == 0
    page = (run / "report.html").read_text()
    assert "<th>Delta (averaged peaks)</th>" in page and "<td>um</td>" in page
    assert "solid fraction after the last lid drop" in page and "solid fraction after the bed settled" in page
    assert "images shown" not in page and "impacts / blows" not in page
    assert "lid_off after its fixed time" in page
    # beside report Table 13 (granlab compare): a single run, so no floor to judge by
    assert "<td>Delta (um)</td>" in page and "<td>137</td><td>590</td>" in page and "no floor: a single run" in page
    # where the plate's set went (granlab.physics.plate_flow): every particle in one of six zones
    assert "<h2>Where the plate's set went</h2>" in page and "of the swept volume at solid fraction" in page
    assert page.count("<tr><td>under</td>") == 3 and page.count("<tr><td>beside</td>") == 3


def test_a_plot_names_each_phase_as_the_stage_does():
    from granlab.report.plots import phase_label
    assert phase_label("impact3", "impact") == "impact 3"
    assert phase_label("blow2", "blow") == "blow 2"
    assert phase_label("lid_off", "impact") == "lid off"    # not "impact 7"
    assert phase_label("settle", "impact") == "settle"


def test_a_broken_image_is_counted_as_not_shown(tmp_path):
    from granlab.report.html import page
    (tmp_path / "p.html").write_text(page("t", ['<img src="data:image/png;base64,AAAA">']))
    assert images_shown(rendered_dom(tmp_path / "p.html")) == (0, 1)


def test_report_of_a_directory_that_is_neither_is_refused(tmp_path):
    proc = granlab_cli("report", str(tmp_path))
    assert proc.returncode == 2 and "neither a run directory" in proc.stderr


def test_report_takes_the_run_directory_as_every_command_does(tiny_run, tmp_path):
    import shutil
    run = tmp_path / "run"
    shutil.copytree(tiny_run[0], run)
    proc = granlab_cli("report", "--run", str(run))
    assert proc.returncode == 0, proc.stderr
    assert (run / "report.html").exists()
    both = granlab_cli("report", str(run), "--run", str(run))
    assert both.returncode == 2 and "one of them" in both.stderr
