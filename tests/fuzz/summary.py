"""Print the figures of a ``make fuzz`` run: cases per reader, slowest case, peak memory, crashes."""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path


def main(report: str, status: str) -> None:
    cases: Counter[str] = Counter()
    slowest: dict[str, float] = {}
    wall: dict[str, float] = {}
    largest: dict[str, int] = {}  # largest growth of the resident size during one case, bytes
    cap = 0
    path = Path(report)
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            d = json.loads(line)
            cases[d["reader"]] += d["cases"]
            slowest[d["reader"]] = max(slowest.get(d["reader"], 0.0), d.get("max_seconds", 0.0))
            wall[d["reader"]] = max(wall.get(d["reader"], 0.0), d.get("max_wall_seconds", 0.0))
            largest[d["reader"]] = max(largest.get(d["reader"], 0), d.get("max_case_bytes", 0))
            cap = max(cap, d.get("cap_bytes", 0))
    for reader, n in sorted(cases.items()):
        print(f"  {reader:<16} {n:>8,} cases, slowest {slowest[reader]:6.2f} s CPU ({wall[reader]:6.2f} s wall), "
              f"largest {largest[reader] / 2**20:7.1f} MiB")
    crashes = "0" if status == "0" else "at least 1 (see the failing test above)"
    print(f"fuzz: {sum(cases.values()):,} cases over {len(cases)} readers; crashes: {crashes}")
    if cases:
        print(f"fuzz: slowest case {max(slowest.values()):.2f} s of CPU time (limit 10 s), "
              f"{max(wall.values()):.2f} s wall; largest case {max(largest.values()) / 2**20:,.1f} MiB of resident "
              f"memory (each case capped at {cap / 2**30:g} GiB more address space)")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "0")
