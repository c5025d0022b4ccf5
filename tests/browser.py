"""Headless Chromium for the page tests: load a page, run checks in it, take a screenshot.

The page is copied beside itself with a script appended that, once every
resource has loaded, writes what it found (images loaded or not, links,
plots with their labels and markers) into the DOM, which Chromium dumps.
Console messages (errors, uncaught exceptions) come out on Chromium's
stderr as ``CONSOLE`` lines. Without a Chromium the tests skip, except in
CI (``CI`` or ``FLEXRR_REQUIRE_BROWSER`` set), where they fail.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
    "--enable-logging=stderr",
    "--v=0",
)

CHECK = """<script>
window.addEventListener('load', () => {
  const out = {images: [], links: [], plots: [], title: document.title};
  for (const img of document.images) out.images.push({src: img.getAttribute('src'), ok: img.complete && img.naturalWidth > 0});
  for (const a of document.querySelectorAll('a[href]')) {
    const h = a.getAttribute('href');
    out.links.push({href: h, ok: h.startsWith('#') ? !!document.getElementById(decodeURIComponent(h.slice(1))) : null});
  }
  for (const s of document.querySelectorAll('svg.plot')) {
    const r = s.getBoundingClientRect();
    out.plots.push({fluent: s.dataset.fluent || null, bounds: s.dataset.bounds ? JSON.parse(s.dataset.bounds) : [],
      impasses: s.dataset.impasses || '', title: s.querySelector('title').textContent, width: r.width, height: r.height,
      labels: [...s.querySelectorAll('[data-label]')].map(e => e.dataset.label),
      markers: [...s.querySelectorAll('g.impasse')].map(g => Number(g.dataset.x))});
  }
  const pre = document.createElement('pre'); pre.id = 'browser-check'; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def chromium() -> str:
    """The Chromium executable; skips the test without one (fails in CI)."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("CI") or os.environ.get("FLEXRR_REQUIRE_BROWSER"):
        pytest.fail("no chromium on PATH, and CI requires the browser tests (.ci/run installs it)")
    pytest.skip("no chromium on PATH (apt-get install chromium to run the browser tests)")


@dataclass(frozen=True)
class Loaded:
    check: dict[str, Any]
    console: list[str]
    screenshot: Path


def _run(browser: str, profile: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [browser, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def load(page: Path, tmp: Path) -> Loaded:
    """Load ``page`` headless: the in-page checks, the console messages and a screenshot in ``tmp``."""
    browser = chromium()
    checked = page.with_name(page.stem + ".checked.html")
    text = page.read_text(encoding="utf-8")
    checked.write_text(text.replace("</body>", CHECK + "</body>"), encoding="utf-8")
    profile = tmp / "chromium-profile"
    done = _run(browser, profile, "--virtual-time-budget=10000", "--dump-dom", checked.as_uri())
    m = re.search(r"<pre id=\"browser-check\">(.*?)</pre>", done.stdout, re.S)
    assert m, f"the page did not finish loading: {done.stderr[-2000:]}"
    check = json.loads(m.group(1).replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&"))
    console = [line for line in done.stderr.splitlines() if ":CONSOLE" in line]
    shot = tmp / (page.stem + ".png")
    _run(browser, profile, "--window-size=1200,2400", f"--screenshot={shot}", page.as_uri())
    checked.unlink()
    return Loaded(check, console, shot)


def check_resources(loaded: Loaded, page: Path) -> None:
    """No console message, every image loaded, every link resolves (in-page anchors or files beside the page)."""
    assert loaded.console == [], loaded.console
    bad = [i["src"] for i in loaded.check["images"] if not i["ok"]]
    assert not bad, f"images that did not load: {bad}"
    for link in loaded.check["links"]:
        href = link["href"]
        if href.startswith("#"):
            assert link["ok"], f"anchor {href} has no target"
        else:
            assert "://" not in href, f"an external link in an offline page: {href}"
            assert (page.parent / href.split("#")[0]).exists(), f"link {href} does not resolve"
    assert loaded.screenshot.is_file() and loaded.screenshot.stat().st_size > 10_000
