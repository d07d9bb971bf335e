"""``langboot serve`` for real: a subprocess on a loopback port, models from files and data."""

from __future__ import annotations

import subprocess

import httpx
import pytest
from typer.testing import CliRunner

from langboot.cli import app
from tests.helpers import free_port
from tests.service.live import LANGBOOT


def test_serve_help_and_bad_model_file(tmp_path):
    runner = CliRunner()
    r = runner.invoke(app, ["serve", "--help"])
    assert r.exit_code == 0
    for flag in ("--model", "--data", "--host", "--port"):
        assert flag in r.output
    r = runner.invoke(app, ["serve", "--model", f"x={tmp_path / 'nope.json'}"])
    assert r.exit_code == 2 and "model file not found" in r.output


@pytest.mark.slow
@pytest.mark.shared
def test_serve_models_from_data_and_files(shared_data, registry, tmp_path):
    registry["demo"].model.save(tmp_path / "demo.json")
    port = free_port()
    proc = subprocess.Popen([LANGBOOT, "serve", "--data", str(shared_data), "--model", f"mine={tmp_path / 'demo.json'}",
                             "--host", "127.0.0.1", "--port", str(port)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(300):
            if proc.poll() is not None:
                pytest.fail(proc.stdout.read().decode())
            try:
                models = httpx.get(f"{url}/api/models", timeout=2).json()
                break
            except httpx.TransportError:
                import time

                time.sleep(0.3)
        else:
            pytest.fail("langboot serve did not start")
        assert [m["name"] for m in models] == ["labeled", "labeled-no-affordances", "recognized",
                                               "recognized-no-affordances", "mine"]
        r = httpx.post(f"{url}/api/models/recognized/instruct",
                       json={"objects": ["yellow small circle", "blue big box"], "instruction": "grasp the ball"})
        assert r.status_code == 200 and r.json()["model"] == "recognized"
    finally:
        proc.terminate()
        proc.wait(timeout=30)
