"""Generate ``docs/figures/saha3-report.png``: the README's picture of a report.

Writes ``dynsimp report saha3 --goal invariant`` into a temporary folder, opens it in headless
Chromium (``/usr/bin/chromium`` or ``$DYNSIMP_CHROMIUM``, driven by Playwright, network refused)
and photographs the formulas and the dependence grid, reduced to a 256-colour PNG (< 200 KB).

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

OUT = Path(__file__).resolve().parents[1] / "figures" / "saha3-report.png"
CHROMIUM = os.environ.get("DYNSIMP_CHROMIUM", "/usr/bin/chromium")


def main() -> None:
    folder = Path(tempfile.mkdtemp())
    page_file = report("saha3", goal="invariant", out=folder / "saha3-report.html",
                       command="dynsimp report saha3 --goal invariant").path
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1000, "height": 900}, device_scale_factor=1)
        url = page_file.resolve().as_uri()
        page.route("**/*", lambda route: route.continue_() if route.request.url == url else route.abort())
        page.goto(url)
        top = page.locator("#formulas").bounding_box()
        grid = page.locator("#dependence").bounding_box()
        clip = {"x": 0, "y": top["y"] - 10, "width": 1000, "height": grid["y"] + grid["height"] - top["y"] + 20}
        png = page.screenshot(clip=clip, full_page=True)
        browser.close()
    image = Image.open(io.BytesIO(png)).convert("RGB").quantize(colors=256)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    image.save(OUT, optimize=True)
    print(f"{OUT} ({OUT.stat().st_size / 1024:.0f} KB, {image.size[0]}x{image.size[1]})")


if __name__ == "__main__":
    main()
