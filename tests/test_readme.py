"""The README's parameter tables are the code's (granlab params --markdown)."""

from pathlib import Path

import pytest

from granlab.cli import params_table
from granlab.config import DcpConfig, LwdConfig, describe

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.mark.parametrize("cls", [LwdConfig, DcpConfig])
def test_readme_lists_every_parameter_with_its_default_and_range(cls):
    assert params_table(describe(cls)) in README.read_text()
