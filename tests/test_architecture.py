"""The architecture (docs/design.md, "Layout"): the layers of pyproject.toml's import contract, each
importing only those below it, no import cycles, and every granlab import at a module's top."""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).parents[1]
PACKAGE = ROOT / "src" / "granlab"
DATA_PACKAGES = {"templates", "stage_files"}     # deck templates and stage files: no Python of ours
ENTRY_POINTS = {"__init__", "__main__"}


def contracts() -> list[dict]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]


def test_the_import_contract_is_kept():
    """import-linter (a kept library) on the installed package: the layers and no cycles."""
    lint = Path(sys.executable).with_name("lint-imports")
    proc = subprocess.run([str(lint), "--config", str(ROOT / "pyproject.toml"), "--no-cache"], cwd=ROOT,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert f"Contracts: {len(contracts())} kept, 0 broken." in proc.stdout


def test_every_module_is_in_a_layer():
    """A new module or subpackage outside the layers would escape the contract."""
    layers = next(c for c in contracts() if c["type"] == "layers")["layers"]
    named = {m.strip().removeprefix("granlab.") for layer in layers for m in layer.split("|")}
    present = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()
               if (p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists()))}
    assert present - named - DATA_PACKAGES - ENTRY_POINTS == set()


def granlab_imports_inside_functions(path: Path) -> list[int]:
    tree = ast.parse(path.read_text())
    lines = []
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("granlab")):
                    lines.append(node.lineno)
                elif isinstance(node, ast.Import) and any(a.name.startswith("granlab") for a in node.names):
                    lines.append(node.lineno)
    return lines


def test_no_granlab_module_is_imported_inside_a_function():
    """Imports inside functions are kept for heavy libraries (lammps, matplotlib, h5py), never to
    break a cycle between granlab's own modules."""
    found = {str(p.relative_to(ROOT)): lines for p in PACKAGE.rglob("*.py")
             if (lines := granlab_imports_inside_functions(p))}
    assert found == {}
