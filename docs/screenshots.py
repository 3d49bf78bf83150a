"""Screenshots of three pages of the built site, by Playwright in Debian's chromium.

Getting started, the API reference at ``solve``, and the study; for looking at what
``make docs`` built (they are not part of the site).

    python docs/screenshots.py [OUT_FOLDER]   # default docs/_build/screenshots
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

SITE = Path(__file__).resolve().parent / "_build" / "html"
PAGES = (
    ("getting-started", "getting-started.html", None),
    ("api-solve", "_generated/api.html", "dt#mmagents\\.solve"),
    ("study", "study.html", None),
)


def main() -> None:
    """Take the three screenshots into the folder given."""
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else SITE.parent / "screenshots"
    out.mkdir(parents=True, exist_ok=True)
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1300, "height": 1000})
        for name, path, anchor in PAGES:
            page.goto((SITE / path).as_uri())
            page.wait_for_load_state("load")
            if anchor is not None:
                page.locator(anchor).scroll_into_view_if_needed()
            page.wait_for_timeout(500)
            page.screenshot(path=out / f"{name}.png")
            print(out / f"{name}.png")
        browser.close()


if __name__ == "__main__":
    main()
