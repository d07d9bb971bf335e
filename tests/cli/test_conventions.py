"""What every command shares: --json (exactly one document of one shape), --version,
python -m langboot, -v logging, one-line errors, text within 100 columns."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

import langboot
from tests.helpers import ROOT, cli_json, run_cli


def _subprocess(*args, **env):
    full = {**os.environ, **env}
    return subprocess.run([sys.executable, "-m", "langboot", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, env=full, timeout=300)


def test_version_and_python_m():
    r = _subprocess("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"langboot {langboot.__version__}"
    assert run_cli("--version").stdout.strip() == f"langboot {langboot.__version__}"


def test_every_results_command_prints_one_json_document(shared_data, tmp_path):
    # cli_json checks: exit 0, exactly one JSON document, keys {command, langboot_version, result}
    model = tmp_path / "m.json"
    learned = cli_json("learn", "--data", shared_data, "-o", model)
    assert learned["n_examples"] == 1270 and learned["with_affordances"] is True
    assert cli_json("structure", "--model", model)["words"]["yellow"] == ["Color"]
    assert len(cli_json("reproduce", "--data", shared_data)["scores"]) == 4
    assert set(cli_json("tables", "--data", shared_data)) == {"table4", "table5"}
    staged = cli_json("-q", "staged", "--data", shared_data, "-o", tmp_path / "s.csv", "--sizes", "100",
                      "--repetitions", "1", "--jobs", "1")
    assert staged["n_runs"] == 2 and [r["size"] for r in staged["summary"]] == [100, 100]
    demo = cli_json("-q", "demo", "--experiments", "30", "--descriptions-per-experiment", "2", "--no-report",
                    "-o", tmp_path / "d")
    assert demo["n_experiments"] == 30 and demo["n_descriptions"] == 60
    sim = cli_json("world", "simulate", "--experiments", "10", "-o", tmp_path / "w")
    assert sim["n_experiments"] == 10
    assert cli_json("speech", "score", "--data", shared_data)["paper"]["n"] == 1270


def test_output_writes_what_is_printed(shared_data, tmp_path):
    out = tmp_path / "table.txt"
    r = run_cli("reproduce", "--data", shared_data, "-o", out)
    assert r.exit_code == 0, r.output
    assert out.read_text() == r.stdout and "with affordances" in r.stdout


def test_verbose_logs_through_logging(shared_data):
    r = _subprocess("-v", "-q", "reproduce", "--data", shared_data)
    assert r.returncode == 0, r.stderr
    assert "labeled descriptions, with affordances: " in " ".join(r.stderr.split())
    quiet = _subprocess("-q", "reproduce", "--data", shared_data)
    assert "arcs, soft" not in quiet.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["tables", "--data", "x", "--format", "pdf"], "Invalid value for '--format'"),
        (["reproduce", "--score", "mdl", "--data", "x"], "Invalid value for '--score'"),
        (["reproduce"], "Missing option '--data'"),
        (["reproduce", "--data", "/nonexistent"], "data folder not found"),
        (["staged", "--data", "x", "-o", "y.csv", "--jobs", "0"], "--jobs must not be 0"),
    ],
)
def test_errors_are_one_line_naming_the_option(args, message):
    r = _subprocess(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in r.stderr, r.stderr


def test_text_output_stays_within_100_columns(tmp_path):
    r = _subprocess("-q", "demo", "--experiments", "40", "--no-report", "-o", tmp_path / "d", COLUMNS="200")
    assert r.returncode == 0, r.stderr
    assert max(len(line) for line in r.stdout.splitlines()) <= 100
