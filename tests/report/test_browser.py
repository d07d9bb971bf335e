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

from tests.helpers import IN_CI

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


def _inspect(page, index: Path) -> dict:
    """Open ``index`` and collect its images, links, ids and failed requests."""
    failed: list[str] = []
    page.on("requestfailed", lambda r: failed.append(r.url))
    page.on("response", lambda r: failed.append(r.url) if r.status >= 400 else None)
    page.goto(index.as_uri(), wait_until="load")
    page.wait_for_function("Array.from(document.images).every(i => i.complete)", timeout=20000)
    return {
        "images": page.evaluate(
            "Array.from(document.images).map(i => ({src: i.src, w: i.naturalWidth, h: i.naturalHeight}))"),
        "links": page.evaluate("Array.from(document.querySelectorAll('a[href]')).map(a => a.href)"),
        "ids": set(page.evaluate("Array.from(document.querySelectorAll('[id]')).map(e => e.id)")),
        "sections": page.evaluate("Array.from(document.querySelectorAll('section')).map(s => s.id)"),
        "title": page.title(),
        "failed": failed,
    }


def _broken(index: Path, seen: dict) -> tuple[list[str], list[str]]:
    """Images that did not render, and links to nothing."""
    images = [i["src"] for i in seen["images"] if i["w"] == 0 or i["h"] == 0]
    links = []
    for href in seen["links"]:
        u = urlparse(href)
        if u.scheme != "file":
            links.append(href)  # self-contained: nothing from the network
        elif u.fragment and Path(unquote(u.path)) == index:
            if u.fragment not in seen["ids"]:
                links.append(href)
        elif not Path(unquote(u.path)).is_file():
            links.append(href)
    return images, links


@pytest.mark.slow
def test_report_renders_in_chromium(report_dir, tmp_path):
    from langboot.report import SECTIONS

    exe = _chromium()
    sync_playwright = _sync_playwright()
    index = report_dir / "index.html"
    # A page with a missing image and a dead link: the checks must catch both.
    control = tmp_path / "control.html"
    control.write_text('<html><body><img src="nothing.svg"><a href="missing.csv">x</a>'
                       '<a href="#nowhere">y</a></body></html>')
    with sync_playwright() as p:
        # Playwright's own browser download cannot work here: use Debian's chromium.
        browser = p.chromium.launch(executable_path=exe, headless=True, args=FLAGS)
        try:
            seen = _inspect(browser.new_page(), index)
            bad = _inspect(browser.new_page(), control)
        finally:
            browser.close()
    assert seen["title"] == "langboot results"
    assert seen["sections"] == list(SECTIONS)
    assert len(seen["images"]) >= 15
    images, links = _broken(index, seen)
    assert not images, f"images that did not render: {images}"
    assert not links, f"broken links: {links}"
    assert not seen["failed"], f"failed requests: {seen['failed']}"
    images, links = _broken(control, bad)
    assert len(images) == 1 and len(links) == 2
