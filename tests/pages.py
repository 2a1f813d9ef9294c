"""Opening the HTML pages in a real headless Chromium (Debian's package, driven by Playwright).

``scripts/test.sh`` finds or installs Chromium (``scripts/browser.sh``) and exports its path as
``EQUIV_BENCH_CHROMIUM``; without one the browser tests are skipped, except where
``EQUIV_BENCH_REQUIRE_BROWSER=1`` (CI, ``.ci/run``), where they fail.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"]
WIDTH = 1280


def chromium_path() -> str | None:
    return os.environ.get("EQUIV_BENCH_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class Rendered:
    """What a page did in the browser."""

    text: str
    images: list[tuple[bool, int]]  #: (complete, natural width) of every <img>
    errors: list[str] = field(default_factory=list)  #: console errors and uncaught exceptions
    scroll_width: int = 0
    links: list[str] = field(default_factory=list)


def browser_fixture() -> Iterator[object]:
    path = chromium_path()
    if path is None:
        if os.environ.get("EQUIV_BENCH_REQUIRE_BROWSER") == "1":
            pytest.fail("EQUIV_BENCH_REQUIRE_BROWSER=1 but no chromium: scripts/browser.sh installs Debian's chromium")
        pytest.skip("no chromium on this machine (scripts/browser.sh installs it)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=path, args=ARGS)
        yield browser
        browser.close()


def open_page(browser: object, page_file: Path, screenshot: Path | None = None) -> Rendered:
    """Load a page from disk at 1280 px wide; collect its text, images, errors and links; optionally a full-page screenshot."""
    page = browser.new_page(viewport={"width": WIDTH, "height": 900})  # type: ignore[attr-defined]
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(page_file.resolve().as_uri(), wait_until="load")
    out = Rendered(
        text=page.inner_text("body"),
        images=[tuple(x) for x in page.evaluate("Array.from(document.images).map(i => [i.complete, i.naturalWidth])")],
        errors=errors,
        scroll_width=int(page.evaluate("document.documentElement.scrollWidth")),
        links=page.evaluate("Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'))"),
    )
    if screenshot is not None:
        page.screenshot(path=str(screenshot), full_page=True)
    page.close()
    return out


def assert_rendered(r: Rendered, *, words: list[str]) -> None:
    """The page rendered: the words present, every image loaded, no JavaScript error, readable at 1280 px."""
    for w in words:
        assert w in r.text, w
    assert r.images and all(complete and width > 0 for complete, width in r.images), r.images
    assert r.errors == [], r.errors
    assert r.scroll_width <= WIDTH, r.scroll_width
