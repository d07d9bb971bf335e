"""Fixtures of the service tests: the app over two demo-world models, and real speech.

The models are learned from the embedded demo world (a smaller one than ``langboot
serve`` learns, to keep the tests quick); speech goes through the real espeak-ng and
pocketsphinx, never a mock.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest

from tests.helpers import IN_CI


def require(ok: bool, what: str, install: str) -> None:
    if ok:
        return
    msg = f"{what} is not installed (install it with `{install}`)"
    if IN_CI:
        pytest.fail(f"CI needs {msg}")
    pytest.skip(msg)


@pytest.fixture(scope="session")
def web_extra() -> None:
    require(importlib.util.find_spec("fastapi") is not None, "the web extra", "pip install 'langboot[web]'")


@pytest.fixture(scope="session")
def registry(web_extra):
    from langboot.service import ModelRegistry
    from langboot.service.registry import demo_models

    return ModelRegistry(demo_models(seed=3, n_experiments=120))


@pytest.fixture(scope="session")
def client(registry):
    from fastapi.testclient import TestClient

    from langboot.service import create_app

    with TestClient(create_app(registry)) as c:
        yield c


@pytest.fixture(scope="session")
def spoken_wav(tmp_path_factory) -> Path:
    """'the robot picks the small ball' spoken by espeak-ng (16 kHz mono WAV)."""
    require(shutil.which("espeak-ng") is not None, "espeak-ng", "apt-get install espeak-ng")
    require(importlib.util.find_spec("pocketsphinx") is not None, "pocketsphinx", "pip install 'langboot[speech]'")
    from langboot.speech import EspeakSynthesizer, write_wav

    path = tmp_path_factory.mktemp("speech") / "instruction.wav"
    write_wav(path, EspeakSynthesizer(voice="en-us+m3").synthesize("the robot picks the small ball"))
    return path
