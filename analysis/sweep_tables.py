"""Publishable tables from a sweep folder: per-level summaries and paired differences.

Usage::

    python analysis/sweep_tables.py runs/sweep [--metrics time_to_coverage_99 coverage]

Prints each table and writes ``summary.csv``, ``paired.csv`` and
``summary.md`` into the folder (:func:`des_swarm.study.report.write_report`).
Written against the library's public API only.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from des_swarm.study import report


def main() -> int:
    """Write and print the tables of one sweep folder."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir", type=Path, help="a sweep folder (des-swarm sweep --out DIR)")
    parser.add_argument("--metrics", nargs="+", default=None, help="metrics to tabulate")
    args = parser.parse_args()
    sweep = report.load(args.dir)
    summary = report.summarise(sweep, metrics=args.metrics)
    paired = report.paired_differences(sweep, metrics=args.metrics)
    print(summary.to_string(index=False))
    print()
    print(paired.to_string(index=False))
    report.write_report(args.dir)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
