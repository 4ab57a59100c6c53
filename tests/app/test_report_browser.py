"""The HTML report opened in a real browser (issue 26): headless Chromium from Debian's packages
(scripts/install_chromium.sh) loads it without a script error, every image is embedded (data: URI)
and decodes (nothing is fetched from the network). A screenshot for a person to look at:
chromium --headless --no-sandbox --screenshot=report.png file:///…/report.html."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from robotol.app.report import ReportOptions, build_report, render_html
from robotol.core.io.project import load_sample

#: Chromium's flags for a sandbox-free, network-free headless run as root.
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run")
#: Written into the page once it has loaded: images found and decoded, and any script error.
PROBE = ("<script>window.__errors=[];"
         "window.addEventListener('error',e=>window.__errors.push(String(e.message)));"
         "window.addEventListener('load',()=>{const i=[...document.images];document.body.setAttribute("
         "'data-probe',i.length+':'+i.filter(x=>x.complete&&x.naturalWidth>0).length+':'"
         "+window.__errors.length)})</script>")


def _chromium() -> str:
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    assert found, "headless Chromium is needed: bash scripts/install_chromium.sh (as root)"
    return found


def _run(browser: str, *args: str) -> subprocess.CompletedProcess[str]:
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([browser, *FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=120, check=False)


def test_the_html_report_renders_in_chromium_with_its_images_embedded(tmp_path: Path) -> None:
    browser = _chromium()
    report = build_report(load_sample("robot-a"), ReportOptions(levels=2, scatter_points=60, scope="survey"))
    text = render_html(report)
    sources = re.findall(r'<img[^>]*src="([^"]+)"', text)
    assert sources, "the report has figures"
    assert all(src.startswith("data:image/") for src in sources)          # embedded, nothing fetched
    page = tmp_path / "report.html"
    page.write_text(text.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    dom = _run(browser, "--dump-dom", page.as_uri())
    assert dom.returncode == 0, dom.stderr[-2000:]
    probe = re.search(r'data-probe="(\d+):(\d+):(\d+)"', dom.stdout)
    assert probe, dom.stdout[-2000:]
    images, decoded, errors = map(int, probe.groups())
    assert images == len(sources)
    assert decoded == images                                               # every image decodes
    assert errors == 0
