"""Write the README's table of bad inputs and faults from the tests that check them.

The rows are tests/blender/test_bad_input.py's CASES (refused: one sentence, the file unchanged) and
KEPT (handled); tests/core/test_readme_table.py fails when the README's copy differs from this.

    .venv/bin/python scripts/bad_input_table.py          # rewrite the table in README.md
"""
from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BEGIN = "<!-- bad-input table: made by scripts/bad_input_table.py from tests/blender/test_bad_input.py -->"
END = "<!-- end of the bad-input table -->"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("{tmp}", "…")


def table() -> str:
    sys.path.insert(0, str(REPO))
    from tests.blender.test_bad_input import CASES, KEPT

    lines = [BEGIN, "",
             f"**Refused** ({len(CASES)} cases): the operator cancels with this sentence and the file is exactly as "
             "it was (checked on the whole file).", "",
             "| | input | action | what the user reads |", "|---|---|---|---|"]
    for i, c in enumerate(CASES, 1):
        lines.append(f"| {i} | {_cell(c.input)} | {c.action} | {_cell(c.sees)} |")
    lines += ["", f"**Handled** ({len(KEPT)} cases):", "",
              "| input | what happens | what stays as it was |", "|---|---|---|"]
    for inp, sees, stays in KEPT:
        lines.append(f"| {_cell(inp)} | {_cell(sees)} | {_cell(stays)} |")
    lines += ["", END]
    return "\n".join(lines)


def readme_with_table(readme: str) -> str:
    if BEGIN not in readme or END not in readme:
        raise ValueError("README.md has no bad-input table markers")
    head, rest = readme.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + table() + tail


def main() -> int:
    path = REPO / "README.md"
    path.write_text(readme_with_table(path.read_text()))
    print(f"wrote the table into {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
