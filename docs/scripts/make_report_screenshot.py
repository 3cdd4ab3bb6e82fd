"""Generate the README's pictures of a report: ``docs/figures/saha3-report-summary.png`` (the
first screen, 1280 x 800: the summary) and ``docs/figures/saha3-report.png`` (the formulas and
the dependence grid).

Writes ``dynsimp report saha3 --goal invariant`` into a temporary folder, opens it in headless
Chromium (``/usr/bin/chromium`` or ``$DYNSIMP_CHROMIUM``, driven by Playwright, network refused)
and photographs both, each reduced to a 256-colour PNG (< 200 KB). It asserts what the README
says of them: the verdict and its three numbers are on the first screen, nothing is wider than
the page.

Run: ``.venv/bin/python docs/scripts/make_report_screenshot.py`` (about 20 s).
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

from PIL import Image
from playwright.sync_api import sync_playwright

from dynsimp.report.html import report

FIGURES = Path(__file__).resolve().parents[1] / "figures"
OUT = FIGURES / "saha3-report.png"
SUMMARY = FIGURES / "saha3-report-summary.png"
CHROMIUM = os.environ.get("DYNSIMP_CHROMIUM", "/usr/bin/chromium")


def save(png: bytes, path: Path) -> None:
    image = Image.open(io.BytesIO(png)).convert("RGB").quantize(colors=256)
    path.parent.mkdir(parents=True, exist_ok=True)
    image.save(path, optimize=True)
    print(f"{path} ({path.stat().st_size / 1024:.0f} KB, {image.size[0]}x{image.size[1]})")


def main() -> None:
    folder = Path(tempfile.mkdtemp())
    page_file = report("saha3", goal="invariant", out=folder / "saha3-report.html",
                       command="dynsimp report saha3 --goal invariant").path
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 800}, device_scale_factor=1)
        url = page_file.resolve().as_uri()
        page.route("**/*", lambda route: route.continue_() if route.request.url == url else route.abort())
        page.goto(url)
        numbers = page.evaluate("""() => Array.from(document.querySelectorAll(
            '#summary .verdict, #summary [data-number]')).map(e => e.getBoundingClientRect().bottom)""")
        assert len(numbers) == 4 and max(numbers) <= 800, numbers  # the verdict and three numbers, unscrolled
        assert page.evaluate("document.documentElement.scrollWidth <= document.documentElement.clientWidth")
        save(page.screenshot(), SUMMARY)
        page.set_viewport_size({"width": 1000, "height": 900})
        top = page.locator("#formulas").bounding_box()
        grid = page.locator("#dependence").bounding_box()
        clip = {"x": 0, "y": top["y"] - 10, "width": 1000, "height": grid["y"] + grid["height"] - top["y"] + 20}
        save(page.screenshot(clip=clip, full_page=True), OUT)
        browser.close()


if __name__ == "__main__":
    main()
