"""Shrink results files by dropping the history points that do not change the best reward.

A history is a best-so-far curve of ``[seconds, best_reward]`` pairs, one per iteration; the
step curve is fully described by its first point, the points where the best reward changes,
and its last point, so the plots and every report figure stay identical. The committed
benchmark's raw histories (one point per PSO iteration or OR-Tools solution) made 61 MB.

Usage: python benchmarks/compact_histories.py results/benchmark/*.jsonl   (rewrites in place)
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path


def compact(history: list[list[float]]) -> list[list[float]]:
    """The first point, every point whose best reward differs from the previous, the last."""
    if len(history) <= 2:
        return history
    kept = [history[0]]
    kept += [point for before, point in zip(history, history[1:-1], strict=False)
             if point[1] != before[1]]
    return [*kept, history[-1]]


def main(paths: list[str]) -> None:
    for name in paths:
        path = Path(name)
        lines = path.read_text(encoding="utf-8").splitlines()
        records = [json.loads(line) for line in lines if line.strip()]
        for record in records:
            record["history"] = compact(record["history"])
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
        before = path.stat().st_size
        os.replace(tmp, path)
        print(f"{path}: {len(records)} records, {before / 1e6:.1f} MB -> "
              f"{path.stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    main(sys.argv[1:])
