"""The parameter tables of docs/parameters.md are the code's (granlab params --markdown)."""

from pathlib import Path

import pytest

from granlab.cli import params_table
from granlab.config.chain import DcpConfig, LwdConfig, describe

PARAMETERS = Path(__file__).resolve().parents[1] / "docs" / "parameters.md"


@pytest.mark.parametrize("cls", [LwdConfig, DcpConfig])
def test_the_parameters_page_lists_every_parameter_with_its_default_and_range(cls):
    assert params_table(describe(cls)) in PARAMETERS.read_text()


def test_every_file_the_readme_and_the_docs_name_is_in_the_repository():
    import re
    root = PARAMETERS.parents[1]
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    named = {(page.name, path) for page in pages for path in
             re.findall(r"`((?:docs|stages|benchmarks|experiments|src|tests|templates)/[\w./-]+\.\w+)`", page.read_text())}
    assert named and not sorted((page, path) for page, path in named if not (root / path).exists())
