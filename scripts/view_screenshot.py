"""A screenshot of a `funnels view` page at one tick, as the README shows it.

    funnels run sequences/cube_reconfiguration.yaml --no-live --log out/cube.jsonl --record out/cube.gif
    funnels view out/cube.jsonl --out out/cube.html
    python scripts/view_screenshot.py out/cube.html --tick 60 --out docs/view.png

Needs selenium and Debian's chromium and chromium-driver (`funnels.browser`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from funnels.browser import headless_chromium


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("page", type=Path, help="a page written by `funnels view`")
    parser.add_argument("--tick", type=int, default=1, help="the tick to show")
    parser.add_argument("--out", type=Path, default=Path("docs/view.png"))
    parser.add_argument("--width", type=int, default=1400)
    parser.add_argument("--height", type=int, default=1100, help="pixels; the page below is cut off")
    args = parser.parse_args()
    browser = headless_chromium(args.width, args.height)
    try:
        browser.get(f"{args.page.resolve().as_uri()}#tick={args.tick}")
        errors = [e["message"] for e in browser.get_log("browser") if e["level"] == "SEVERE"]
        if errors:
            raise SystemExit(f"{args.page}: the page logged errors: {errors}")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        browser.save_screenshot(str(args.out))
    finally:
        browser.quit()
    print(args.out)


if __name__ == "__main__":
    main()
