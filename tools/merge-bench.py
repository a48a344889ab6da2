#!/usr/bin/env python3
"""Replaces the rows of some effects in docs/bench/{bench,passes}.csv by those of a new run.

    python3 tools/merge-bench.py NEW_DIR fog[,glow] [DOCS_DIR]

NEW_DIR holds the new run's bench.csv and passes.csv (the first column is the effect); rows of
the other effects stay as they are, in their order, and the new rows take the place of the old
ones of their effect (appended where the effect had none)."""
import sys
from pathlib import Path


def merge(old: Path, new: Path, effects: set) -> None:
    old_lines = old.read_text().splitlines()
    new_lines = new.read_text().splitlines()
    header, rows = old_lines[0], old_lines[1:]
    fresh = [l for l in new_lines[1:] if l.split(",", 1)[0] in effects]
    out, placed = [header], False
    for l in rows:
        if l.split(",", 1)[0] in effects:
            if not placed:
                out.extend(fresh)
                placed = True
        else:
            out.append(l)
    if not placed:
        out.extend(fresh)
    old.write_text("\n".join(out) + "\n")
    print(f"{old}: {len(fresh)} rows of {sorted(effects)} from {new}")


def main() -> None:
    new_dir = Path(sys.argv[1])
    effects = set(sys.argv[2].split(","))
    docs = Path(sys.argv[3]) if len(sys.argv) > 3 else Path("docs/bench")
    for name in ["bench.csv", "passes.csv"]:
        merge(docs / name, new_dir / name, effects)


if __name__ == "__main__":
    main()
