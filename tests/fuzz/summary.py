"""Print the figures of a ``make fuzz`` run: cases per reader, total, crashes."""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path


def main(report: str, status: str) -> None:
    cases: Counter[str] = Counter()
    path = Path(report)
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            d = json.loads(line)
            cases[d["reader"]] += d["cases"]
    for reader, n in sorted(cases.items()):
        print(f"  {reader:<14} {n:>8,} cases")
    crashes = "0" if status == "0" else "at least 1 (see the failing test above)"
    print(f"fuzz: {sum(cases.values()):,} cases over {len(cases)} readers; crashes: {crashes}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "0")
