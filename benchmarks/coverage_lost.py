"""Lines the test suite covered at an old commit and no longer covers: the check of issue 26, item 7.

Run pytest-cov on each tree (``pytest --cov=rmdijkstra --cov-report=json:FILE``), then::

    python benchmarks/coverage_lost.py OLD.json OLD_SRC NEW.json NEW_SRC

A refactor moves and renames lines, so a line is followed by its text, not its number: each covered line
of the old tree (its source stripped of indentation) is looked for among the new tree's lines. It is

- **kept** when as many lines with its text are covered in the new tree as were in the old;
- **lost** when the new tree covers fewer copies of it and leaves a copy uncovered: printed, file and line,
  for review (fewer copies in all, all covered, is code merged: kept);
- **rewritten** when no line of the new tree has its text (the code was changed): counted, and listed with
  ``--rewritten``, since a rewritten line's coverage is judged by the new tree's own report.

Lines that say nothing alone (``)``, ``else:``, ``return``, a docstring's quote) are not followed.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

# A stripped line shorter than this ("else:", "try:", ")") is too common to follow by its text.
SHORTEST_FOLLOWED = 8


def covered_texts(report: Path, source: Path) -> tuple[Counter, Counter, dict[str, list[tuple[str, int]]]]:
    """The covered lines' texts (a multiset), every line's text, and where each covered text is.

    Parameters
    ----------
    report : Path
        A coverage.py JSON report.
    source : Path
        The folder holding the package the report names (its ``src``).

    Returns
    -------
    covered, present : Counter
        Covered lines' texts, and all executable-or-not lines' texts, of every file, with multiplicity.
    where : dict
        Covered text -> [(file, line number), ...].
    """
    files = json.loads(report.read_text())["files"]
    covered: Counter = Counter()
    present: Counter = Counter()
    where: dict[str, list[tuple[str, int]]] = {}
    for name, data in files.items():
        path = _find(source, name)
        lines = path.read_text().splitlines()
        present.update(text for text in (line.strip() for line in lines) if len(text) >= SHORTEST_FOLLOWED)
        for number in data["executed_lines"]:
            text = lines[number - 1].strip()
            if len(text) >= SHORTEST_FOLLOWED:
                covered[text] += 1
                where.setdefault(text, []).append((name, number))
    return covered, present, where


def _find(source: Path, name: str) -> Path:
    """The file a report names, under ``source`` (reports name files from where pytest ran)."""
    parts = Path(name).parts
    start = parts.index("rmdijkstra") if "rmdijkstra" in parts else 0
    return source.joinpath(*parts[start:])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old_report", type=Path)
    parser.add_argument("old_source", type=Path, help="the old tree's src folder")
    parser.add_argument("new_report", type=Path)
    parser.add_argument("new_source", type=Path, help="the new tree's src folder")
    parser.add_argument("--rewritten", action="store_true", help="list the rewritten lines too")
    args = parser.parse_args(argv)
    old, _, old_where = covered_texts(args.old_report, args.old_source)
    new, new_present, _ = covered_texts(args.new_report, args.new_source)
    kept = lost = rewritten = 0
    lost_lines, rewritten_lines = [], []
    for text, count in old.items():
        if new_present[text] == 0:
            rewritten += count
            rewritten_lines.extend((place, text) for place in old_where[text])
            continue
        # Lost only where the new tree holds an uncovered copy: fewer copies in all is code merged, not lost.
        missing = min(max(0, count - new[text]), max(0, new_present[text] - new[text]))
        kept += count - missing
        if missing:
            lost += missing
            lost_lines.extend((place, text) for place in old_where[text][:missing])
    for (name, number), text in sorted(lost_lines):
        print(f"lost  {name}:{number}: {text}")
    if args.rewritten:
        for (name, number), text in sorted(rewritten_lines):
            print(f"rewritten  {name}:{number}: {text}")
    print(
        f"| old covered lines followed | kept covered | lost | rewritten |\n|---|---|---|---|\n"
        f"| {kept + lost + rewritten} | {kept} | {lost} | {rewritten} |"
    )
    for label, report in (("old", args.old_report), ("new", args.new_report)):
        totals = json.loads(report.read_text())["totals"]
        print(
            f"{label}: {totals['covered_lines']} of {totals['num_statements']} statements covered "
            f"({totals['percent_covered']:.1f} %)"
        )
    return 1 if lost else 0


if __name__ == "__main__":
    raise SystemExit(main())
