"""The README's table of bad inputs is the one the tests check (scripts/bad_input_table.py makes it)."""
from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_the_readme_table_is_current():
    sys.path.insert(0, str(REPO / "scripts"))
    from bad_input_table import readme_with_table

    readme = (REPO / "README.md").read_text()
    assert readme_with_table(readme) == readme, "run: .venv/bin/python scripts/bad_input_table.py"
