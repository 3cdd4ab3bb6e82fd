"""The written report opened in a real browser: headless Chromium (Debian's ``chromium``,
``/usr/bin/chromium``) driven by Playwright, with the network blocked.

Checks: no console errors, no request leaves the file, every formula laid out as MathML
(native ``math`` layout, non-zero size), every figure non-zero, the element count the page shows
equals :func:`dynsimp.analyze`'s, the page prints to PDF; a screenshot is kept in the test's
temporary folder. When the browser cannot start the tests FAIL: ``make test`` and ``.ci/run``
install it (``make browser``).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

import dynsimp
from dynsimp.analysis import analyze
from dynsimp.report.html import report

CHROMIUM = os.environ.get("DYNSIMP_CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="session")
def browser():
    """One headless Chromium for the whole session."""
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} not found: run `make browser` (apt-get install chromium) or set DYNSIMP_CHROMIUM")
    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(
            executable_path=CHROMIUM,
            # root in CI containers needs --no-sandbox; the proxy and resolver rules are a second
            # wall behind the request routing: nothing could reach a network even if let through
            args=["--no-sandbox", "--proxy-server=http://127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND"],
        )
        yield launched
        launched.close()


class Opened:
    """A page opened from a file with every other request refused and recorded."""

    def __init__(self, browser, path: Path, print_media: bool = False) -> None:
        self.url = path.resolve().as_uri()
        self.context = browser.new_context(viewport={"width": 1100, "height": 900}, offline=True)
        self.refused: list[str] = []
        self.requests: list[str] = []
        self.errors: list[str] = []
        self.context.route("**/*", self._route)
        self.page = self.context.new_page()
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        if print_media:
            self.page.emulate_media(media="print")
        self.page.goto(self.url, wait_until="load")

    def _route(self, route) -> None:
        if route.request.url == self.url:
            route.continue_()
        else:
            self.refused.append(route.request.url)
            route.abort()

    def close(self) -> None:
        self.context.close()


def _pages(tmp_path_factory):
    folder = tmp_path_factory.mktemp("browser")
    plain = report("saha3", out=folder / "saha3-report.html", samples=500)
    goal = report("saha3", goal="invariant", out=folder / "saha3-invariant-report.html", samples=500,
                  configurations=2000)
    return {"plain": plain, "goal": goal}


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    return _pages(tmp_path_factory)


@pytest.mark.parametrize("which", ["plain", "goal"])
def test_report_renders_offline_in_chromium(browser, pages, which, tmp_path):
    written = pages[which]
    opened = Opened(browser, written.path)
    page = opened.page
    try:
        assert opened.errors == []
        assert opened.refused == []
        assert set(opened.requests) == {opened.url}  # the file itself, nothing else

        # every formula is laid out by the browser's MathML engine, with a size
        maths = page.evaluate(
            """() => Array.from(document.querySelectorAll('math')).map(m => {
                 const r = m.getBoundingClientRect();
                 return {w: r.width, h: r.height, display: getComputedStyle(m).display,
                         ns: m.namespaceURI};
               })"""
        )
        assert len(maths) > 0
        for m in maths:
            assert m["ns"] == "http://www.w3.org/1998/Math/MathML"
            assert "math" in m["display"]  # "block math" / "inline math": native MathML layout
            assert m["w"] > 0 and m["h"] > 0

        # every figure (inline SVG) has a size
        figures = page.evaluate(
            """() => Array.from(document.querySelectorAll('svg')).map(s => {
                 const r = s.getBoundingClientRect(); return [r.width, r.height]; })"""
        )
        assert figures and all(w > 0 and h > 0 for w, h in figures)
        assert page.evaluate("document.images.length") == 0

        # the page shows every element the analysis has, by name
        analysis = analyze(dynsimp.models.saha3())
        shown = page.evaluate("() => Array.from(document.querySelectorAll('.formula[data-element]'))"
                              ".map(f => f.dataset.element)")
        assert shown == [e.name for e in [*analysis.elements, *analysis.gravity]]
        varying = [e.name for e in [*analysis.elements, *analysis.gravity] if e.classification == "varying"]
        assert page.evaluate("() => Array.from(document.querySelectorAll('[data-sweep]')).map(f => f.dataset.sweep)") \
            == varying
        if which == "goal":
            assert page.locator("#design").is_visible()
            # within the default envelopes the goal needs link 2's envelope grown: the page says so
            assert "needs mass outside the envelopes" in page.locator("#design").inner_text()

        shot = tmp_path / f"saha3-{which}.png"
        page.screenshot(path=str(shot), full_page=True)
        assert shot.stat().st_size > 10_000
        keep = os.environ.get("DYNSIMP_SCREENSHOTS")  # CI: a folder to keep screenshots as artifacts
        if keep:
            Path(keep).mkdir(parents=True, exist_ok=True)
            shutil.copy(shot, Path(keep) / shot.name)
    finally:
        opened.close()


def test_report_prints_to_pdf(browser, pages, tmp_path):
    """Under the print stylesheet the formulas and figures keep their size, and a PDF is made."""
    opened = Opened(browser, pages["goal"].path, print_media=True)
    try:
        page = opened.page
        assert page.evaluate("getComputedStyle(document.querySelector('nav')).display") == "none"
        sizes = page.evaluate(
            "() => Array.from(document.querySelectorAll('math, svg')).map(e => e.getBoundingClientRect().width)"
        )
        assert sizes and min(sizes) > 0
        pdf = tmp_path / "saha3-invariant.pdf"
        page.pdf(path=str(pdf), format="A4", print_background=True)
        assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 20_000
        assert opened.errors == [] and opened.refused == []
    finally:
        opened.close()


def test_a_page_that_fetches_is_caught(browser, tmp_path):
    """The harness itself can fail: a page asking for a stylesheet from a CDN is refused and seen."""
    path = tmp_path / "fetching.html"
    path.write_text('<!DOCTYPE html><html><head><link rel="stylesheet" href="https://cdn.example.org/x.css">'
                    "</head><body><math><mi>x</mi></math></body></html>")
    opened = Opened(browser, path)
    try:
        assert opened.refused == ["https://cdn.example.org/x.css"]
    finally:
        opened.close()
