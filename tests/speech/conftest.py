"""Fixtures of the speech tests: the real tools (espeak-ng, pocketsphinx), never mocked.

On a user's machine a missing tool skips the tests that need it; in CI (CI=true) it
fails them, so that nothing is skipped there for a missing tool.
"""

from __future__ import annotations

import importlib.util
import shutil

import pytest

from tests.helpers import IN_CI


def _require(ok: bool, what: str, install: str) -> None:
    if ok:
        return
    msg = f"{what} is not installed (install it with `{install}`)"
    if IN_CI:
        pytest.fail(f"CI needs {msg}")
    pytest.skip(msg)


@pytest.fixture(scope="session")
def espeak() -> None:
    _require(shutil.which("espeak-ng") is not None, "espeak-ng", "apt-get install espeak-ng")


@pytest.fixture(scope="session")
def pocketsphinx() -> None:
    _require(importlib.util.find_spec("pocketsphinx") is not None, "pocketsphinx", "pip install pocketsphinx")


@pytest.fixture(scope="session")
def recognizer(pocketsphinx):
    from langboot.speech import PocketsphinxRecognizer

    return PocketsphinxRecognizer(lattice=False)


@pytest.fixture(scope="session")
def lattice_recognizer(pocketsphinx):
    from langboot.speech import PocketsphinxRecognizer

    return PocketsphinxRecognizer(lattice=True, n_best=10)


@pytest.fixture(scope="session")
def adaptation_tools(pocketsphinx) -> None:
    from langboot.speech import adaptation

    _require(adaptation.tools_available(), "the MLLR tools (sphinx_fe, bw, mllr_solve, "
             "pocketsphinx_mdef_convert)", adaptation.ADAPTATION_INSTALL)
