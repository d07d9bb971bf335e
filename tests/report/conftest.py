"""Fixtures of the report tests: one report on the authors' data, shared by the tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from langboot.report import write_report


@pytest.fixture(scope="session")
def report_progress() -> list[tuple[str, int, int]]:
    return []


@pytest.fixture(scope="session")
def report_dir(corpus, tmp_path_factory, report_progress) -> Path:
    """The report on the authors' data (2 repetitions per size: a quick staged run)."""
    out = tmp_path_factory.mktemp("report") / "out"
    write_report(corpus, out, repetitions=2, n_jobs=1, seed=5, progress=lambda *a: report_progress.append(a))
    return out
