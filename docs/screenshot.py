"""Screenshot the built documentation site's index page with headless chromium.

    python docs/screenshot.py [--html docs/_build/html] [--out docs/_build/screenshot.png]

Build the site first (``sphinx-build -W --keep-going -b html docs docs/_build/html``). The browser
is Debian's ``chromium`` (``apt-get install chromium``; ``chromium-browser`` and
``google-chrome`` are tried too, or give ``--browser``). Checks that the page opened: the PNG is
written, is a PNG, is not tiny, and is not one flat colour (a blank page; read with
matplotlib). Exit codes: 0 the
screenshot is good, 1 it is missing or blank, 2 no browser was found (``--skip-missing``: print
that it was skipped and exit 0, for CI machines that cannot install one).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def find_browser(given: str | None) -> str | None:
    """The browser to run: ``given`` (a name on PATH or a path), else the first of :data:`BROWSERS`."""
    for name in (given,) if given else BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    return None


def png_is_blank(path: Path) -> bool:
    """True when ``path`` is not a PNG or its pixels are all one colour (a blank page)."""
    if not path.read_bytes()[:8] == PNG_SIGNATURE:
        return True
    from matplotlib.image import imread  # a dependency of forcespace (Pillow underneath)

    img = imread(path)
    return float(img.max() - img.min()) == 0.0


def screenshot(browser: str, page: Path, out: Path, size: str = "1280,900", timeout: float = 60.0) -> None:
    """Open ``page`` in headless ``browser`` and write a ``size`` screenshot to ``out``."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            browser,
            "--headless",
            "--no-sandbox",  # CI runs as root, where chromium's sandbox refuses to start
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--hide-scrollbars",
            f"--user-data-dir={profile}",
            f"--window-size={size}",
            f"--screenshot={out}",
            page.resolve().as_uri(),
        ]
        subprocess.run(cmd, check=True, timeout=timeout, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--html", type=Path, default=ROOT / "_build" / "html", help="the built site")
    ap.add_argument("--out", type=Path, default=ROOT / "_build" / "screenshot.png")
    ap.add_argument("--browser", help="browser executable (default: chromium, chromium-browser, google-chrome)")
    ap.add_argument("--skip-missing", action="store_true", help="no browser: say so and exit 0")
    args = ap.parse_args(argv)
    page = args.html / "index.html"
    if not page.is_file():
        print(f"{page} does not exist: build the site first", file=sys.stderr)
        return 1
    browser = find_browser(args.browser)
    if browser is None:
        print("screenshot skipped: no chromium found (apt-get install chromium)", file=sys.stderr)
        return 0 if args.skip_missing else 2
    args.out.unlink(missing_ok=True)
    try:
        screenshot(browser, page, args.out)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as e:
        err = getattr(e, "stderr", b"") or b""
        print(f"{browser} failed: {e}\n{err.decode(errors='replace')[-2000:]}", file=sys.stderr)
        return 1
    if not args.out.is_file() or args.out.stat().st_size < 2000 or png_is_blank(args.out):
        print(f"{args.out}: no screenshot, or a blank one", file=sys.stderr)
        return 1
    print(f"screenshot of {page}: {args.out} ({args.out.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
