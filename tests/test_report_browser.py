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


# --- the first screen, wrapping, the targeted verification and the legend (issue 16) ---------

FIRST_SCREEN = {"width": 1280, "height": 800}


@pytest.fixture(scope="module")
def block_page(tmp_path_factory):
    """saha3, invariant on the joint 2-3 block (i_11 stays varying), limits lifted."""
    from no_envelopes import LIFTED

    folder = tmp_path_factory.mktemp("block")
    return report("saha3", goal="invariant", joints="2-3", out=folder / "saha3-block.html", samples=300,
                  configurations=2000, envelopes=False, **LIFTED)


def _opened(browser, path: Path, viewport: dict) -> Opened:
    opened = Opened(browser, path)
    opened.page.set_viewport_size(viewport)
    return opened


def test_first_screen_shows_the_verdict_and_its_three_numbers(browser, block_page):
    """At 1280 x 800, without scrolling: the verdict, the targeted spread (Pinocchio's, over the
    verification's states), the added mass and the worst peak torque vs its effort limit."""
    import numpy as np

    from pin_reference import PinReference

    opened = _opened(browser, block_page.path, FIRST_SCREEN)
    try:
        page = opened.page
        inside = page.evaluate(
            """() => Array.from(document.querySelectorAll('#summary .verdict, #summary [data-number]')).map(e => {
                 const r = e.getBoundingClientRect();
                 return {text: e.innerText, top: r.top, bottom: r.bottom, left: r.left, right: r.right,
                         shown: r.width > 0 && r.height > 0 && getComputedStyle(e).visibility === 'visible'};
               })"""
        )
        assert len(inside) == 4  # the verdict and three numbers
        for item in inside:
            assert item["shown"] and item["top"] >= 0 and item["bottom"] <= FIRST_SCREEN["height"]
            assert item["right"] <= FIRST_SCREEN["width"]
        verdict, spread, mass, peak = (item["text"] for item in inside)
        assert "feasible, verified" in verdict
        robot = block_page.robot
        lows = [j.limits.lower for j in robot.joints]
        highs = [j.limits.upper for j in robot.joints]
        Q = np.random.default_rng(1).uniform(lows, highs, size=(2000, robot.dof))
        reference = PinReference(robot)
        M = np.array([reference.gim(q) for q in Q])
        expected = max(np.ptp(M[:, i, j]) for i, j in ((1, 1), (2, 1), (2, 2)))
        assert f"{expected:.3g} →" in spread and "the joint 2-3 block" in spread
        assert "added mass" in mass and "kg" in mass
        assert "worst peak torque vs effort limit: joint" in peak and "of the limit" in peak
    finally:
        opened.close()


def _overflow(page) -> dict:
    """The page's horizontal overflow: document scroll width, elements past the body's right
    edge, and scroll boxes whose content is wider than they are."""
    return page.evaluate(
        """() => {
             const body = document.body.getBoundingClientRect();
             const width = document.documentElement.clientWidth;
             const past = Array.from(document.querySelectorAll('body *'))
               .filter(e => e.getBoundingClientRect().right > Math.min(width, body.right) + 1)
               .map(e => e.tagName + ' ' + (e.closest('[data-element]') || {dataset: {}}).dataset.element);
             const scrolled = Array.from(document.querySelectorAll('body *'))
               .filter(e => e.scrollWidth > e.clientWidth + 1 && e.clientWidth > 0 &&
                            ['auto', 'scroll'].includes(getComputedStyle(e).overflowX))
               .map(e => e.tagName);
             return {scroll: document.documentElement.scrollWidth, width: width, past: past.slice(0, 10),
                     scrolled: scrolled.slice(0, 10)};
           }"""
    )


@pytest.mark.parametrize("width", [1280, 800])
def test_long_formulas_wrap_inside_the_page(browser, tmp_path, width):
    """PUMA 560's GIM elements (its i_11 has dozens of terms) wrap at the page width: nothing
    reaches past the page, nothing scrolls sideways, and the longest formula takes several lines."""
    from dynsimp.report.html import analysis_html

    analysis = analyze(dynsimp.models.puma560())
    path = tmp_path / "puma560-formulas.html"
    path.write_text(f'<!DOCTYPE html><html><head><meta charset="utf-8"></head><body class="dynsimp">'
                    f"{analysis_html(analysis)}</body></html>")
    opened = _opened(browser, path, {"width": width, "height": 800})
    try:
        found = _overflow(opened.page)
        assert found["scroll"] <= found["width"], found
        assert found["past"] == [] and found["scrolled"] == [], found
        lines = opened.page.evaluate(
            """() => Array.from(document.querySelectorAll('.formula[data-element] .terms')).map(t => {
                 const tops = new Set(Array.from(t.children).map(m => Math.round(m.getBoundingClientRect().top)));
                 return tops.size; })"""
        )
        assert max(lines) >= 3  # the longest sum is broken over lines, not cut or scrolled
    finally:
        opened.close()


def test_page_has_no_element_wider_than_the_page(browser, block_page):
    opened = _opened(browser, block_page.path, FIRST_SCREEN)
    try:
        found = _overflow(opened.page)
        assert found["scroll"] <= found["width"] and found["past"] == [] and found["scrolled"] == [], found
    finally:
        opened.close()


def test_targeted_verification_and_the_colour_legend_are_shown(browser, block_page):
    """The verification lists the targeted block's elements (beside the whole matrix, labelled),
    and the legend's swatches are drawn in the colours the figures use."""
    from dynsimp.report.figures import LEGEND

    opened = _opened(browser, block_page.path, FIRST_SCREEN)
    try:
        page = opened.page
        targeted = page.locator('[data-verification="targeted"]')
        assert targeted.is_visible()
        names = page.evaluate("""() => Array.from(document.querySelectorAll(
            '[data-verification="targeted"] tbody tr td:first-child')).map(td => td.innerText)""")
        assert sorted(names) == ["i_22", "i_32", "i_33"]
        assert "not targeted by the goal" in page.locator('[data-verification="whole"]').inner_text()
        assert page.locator('[data-figure="targeted"] svg').bounding_box()["height"] > 0
        legend = page.locator("[data-legend]").first
        assert legend.is_visible()
        swatches = page.evaluate("""() => Array.from(document.querySelector('[data-legend]')
            .querySelectorAll('[data-colour] i')).map(i => getComputedStyle(i).backgroundColor)""")

        def rgb(hex_colour: str) -> str:
            r, g, b = (int(hex_colour[k : k + 2], 16) for k in (1, 3, 5))
            return f"rgb({r}, {g}, {b})"

        assert swatches == [rgb(c) for c, _ in LEGEND]
        texts = page.evaluate("() => Array.from(document.querySelectorAll('[data-legend] .key')).map(k => k.innerText)")
        assert "original arm" in texts and "design" in texts
    finally:
        opened.close()
