"""The report in a real browser: Debian's headless Chromium driven by Playwright.

Every image must have loaded (``naturalWidth > 0``) and every link must resolve. On a
user's machine without Chromium (or Playwright) the test skips; in CI (``CI=true``) it
fails instead.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from tests.conftest import IN_CI

CHROMIUM = "/usr/bin/chromium"
# Flags that work in this sandbox (no GPU, no network but loopback, no first-run UI).
FLAGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync",
]


def _chromium() -> str:
    path = CHROMIUM if Path(CHROMIUM).exists() else shutil.which("chromium")
    if path is None:
        msg = "Debian's chromium is needed for the browser test: apt-get install chromium"
        if IN_CI:
            pytest.fail(msg)
        pytest.skip(msg)
    return path


def _sync_playwright():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if IN_CI:
            pytest.fail("CI needs playwright (pip install playwright)")
        pytest.skip("playwright is not installed")
    return sync_playwright


@pytest.mark.slow
def test_report_renders_in_chromium(report_dir, tmp_path):
    exe = _chromium()
    sync_playwright = _sync_playwright()
    index = report_dir / "index.html"
    failed: list[str] = []
    with sync_playwright() as p:
        # Playwright's own browser download cannot work here: use Debian's chromium.
        browser = p.chromium.launch(executable_path=exe, headless=True, args=FLAGS)
        try:
            context = browser.new_context()
            page = context.new_page()
            page.on("requestfailed", lambda r: failed.append(r.url))
            page.on("response", lambda r: failed.append(r.url) if r.status >= 400 else None)
            page.goto(index.as_uri(), wait_until="load")
            page.wait_for_function("Array.from(document.images).every(i => i.complete)", timeout=20000)
            images = page.evaluate(
                "Array.from(document.images).map(i => ({src: i.src, w: i.naturalWidth, h: i.naturalHeight}))"
            )
            links = page.evaluate("Array.from(document.querySelectorAll('a[href]')).map(a => a.href)")
            ids = set(page.evaluate("Array.from(document.querySelectorAll('[id]')).map(e => e.id)"))
            title = page.title()
            sections = page.evaluate("Array.from(document.querySelectorAll('section')).map(s => s.id)")
        finally:
            browser.close()
    assert title == "langboot results"
    assert len(sections) == 11
    assert len(images) >= 15
    broken = [i["src"] for i in images if i["w"] == 0 or i["h"] == 0]
    assert not broken, f"images that did not render: {broken}"
    assert not failed, f"failed requests: {failed}"
    for href in links:
        u = urlparse(href)
        assert u.scheme == "file", href  # self-contained: nothing from the network
        if u.fragment and Path(unquote(u.path)) == index:
            assert u.fragment in ids, href
        else:
            assert Path(unquote(u.path)).is_file(), f"broken link: {href}"
