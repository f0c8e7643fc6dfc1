"""Open a report in headless Chromium: did every section and image render, with no request
leaving the page?  Optionally a full-page screenshot (``neckopt report DIR --screenshot``)."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import NeckoptError

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "chrome")


def find_browser() -> str:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    raise NeckoptError("no Chromium found (Debian: apt-get install chromium)")


def _chromium(*args, timeout=240, local=False):
    # every host name resolves to nothing: a report that tried to fetch anything would show it
    # (``local``: but 127.0.0.1, where the live view is served)
    rules = "MAP * ~NOTFOUND" + (", EXCLUDE 127.0.0.1" if local else "")
    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            find_browser(),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            f"--user-data-dir={profile}",
            f"--host-resolver-rules={rules}",
            *args,
        ]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def inspect(report, screenshot=None, width: int = 1280, height: int | None = None) -> dict:
    """``{"images": (decoded, total), "resources": fetched, "sections": n, "hover": points with hover
    text (inline SVG), "plots": interactive (plotly) plots drawn, "plot_ids": their ids, "unhovered":
    their traces without hover text, "plot_errors": [...], "titles": [...], "partial": bool,
    "height": the page's scrollHeight in px}`` read back
    from the page after load (the report's own check script), and a screenshot of the whole page
    (``height``: of its first ``height`` px only).  ``report``: a file or an http URL (the live view)."""
    url = str(report) if str(report).startswith(("http://", "https://")) else Path(report).resolve().as_uri()
    local = url.startswith("http://127.0.0.1:")
    budget = "--virtual-time-budget=3000" if local else "--virtual-time-budget=10000"  # the live view reloads at 5 s
    r = _chromium(f"--window-size={width},1000", budget, "--dump-dom", url, local=local)
    body = re.search(r"<body([^>]*)>", r.stdout)
    if r.returncode != 0 or body is None:
        raise NeckoptError(f"Chromium could not render {report}: {r.stderr.strip()[-500:]}")
    attrs = dict(re.findall(r'data-(\w+)="([^"]*)"', body.group(1)))
    if "images" not in attrs:
        raise NeckoptError(f"{report}: the page's check script did not run")
    ok, total = (int(v) for v in attrs["images"].split("/"))
    out = {
        "images": (ok, total),
        "resources": int(attrs.get("resources", -1)),
        "sections": int(attrs["sections"]),
        "hover": int(attrs.get("hover", 0)),
        "height": int(attrs.get("height", 0)) or None,
        "plots": int(attrs.get("plots", 0)),
        "plot_ids": attrs.get("plotids", "").split(),
        "unhovered": attrs.get("unhovered", "").split(),
        "plot_errors": [e for e in attrs.get("ploterrors", "").split(" | ") if e],
        "titles": re.findall(r"<h2>(.*?)</h2>", r.stdout),
        "partial": 'class="partial"' in r.stdout,
    }
    if screenshot is not None:
        height = height or out["height"] or 6000
        s = _chromium(
            f"--window-size={width},{height}", budget, f"--screenshot={Path(screenshot).resolve()}", url, local=local
        )
        if s.returncode != 0 or not Path(screenshot).exists():
            raise NeckoptError(f"Chromium could not take a screenshot of {report}: {s.stderr.strip()[-500:]}")
    return out


def probe(page, script: str, width: int = 1280, budget_ms: int = 10000):
    """What the JavaScript ``script`` returns (JSON; a value or a promise of one) on ``page`` (an HTML
    file) once it has loaded and drawn its interactive plots, in headless Chromium with every
    host name unresolvable."""
    import html as html_
    import json

    text = Path(page).read_text(encoding="utf-8")
    hook = (
        "<script>window.addEventListener('load',function(){Promise.all(window.neckoptPlots||[])"
        ".then(function(){return (function(){" + script + "})();}).then(function(v){"
        "var p=document.createElement('pre');p.id='neckopt-probe';p.textContent=JSON.stringify(v);"
        "document.body.appendChild(p);});});</script>"
    )
    text = text.replace("</body>", hook + "</body>", 1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "probe.html"
        path.write_text(text, encoding="utf-8")
        r = _chromium(f"--window-size={width},2000", f"--virtual-time-budget={budget_ms}", "--dump-dom", path.as_uri())
    found = re.search(r"<pre id=\"neckopt-probe\">(.*?)</pre>", r.stdout, re.S)
    if r.returncode != 0 or found is None:
        raise NeckoptError(f"Chromium could not run the probe on {page}: {r.stderr.strip()[-500:]}")
    return json.loads(html_.unescape(found.group(1)))


_BOXES = (
    "<script>window.addEventListener('load',function(){var out=[];"
    "document.querySelectorAll('svg text').forEach(function(t){var b=t.getBoundingClientRect();"
    "out.push([t.textContent,b.left,b.top,b.right,b.bottom]);});"
    "var p=document.createElement('pre');p.id='neckopt-boxes';p.textContent=JSON.stringify(out);"
    "document.body.appendChild(p);});</script>"
)


def text_boxes(page, width: int = 1280) -> list[tuple[str, float, float, float, float]]:
    """``(text, left, top, right, bottom)`` in CSS pixels of every SVG ``<text>`` of ``page`` (an
    HTML file or an SVG file) as headless Chromium lays it out at ``width``."""
    import html as html_
    import json

    text = Path(page).read_text(encoding="utf-8")
    if not text.lstrip().startswith("<!DOCTYPE html"):
        text = f"<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>{text}</body></html>"
    text = text.replace("</body>", _BOXES + "</body>", 1) if "</body>" in text else text + _BOXES
    with tempfile.TemporaryDirectory() as tmp:
        probe = Path(tmp) / "probe.html"
        probe.write_text(text, encoding="utf-8")
        r = _chromium(f"--window-size={width},2000", "--virtual-time-budget=5000", "--dump-dom", probe.as_uri())
    found = re.search(r"<pre id=\"neckopt-boxes\">(.*?)</pre>", r.stdout, re.S)
    if r.returncode != 0 or found is None:
        raise NeckoptError(f"Chromium could not lay out {page}: {r.stderr.strip()[-500:]}")
    return [tuple(b) for b in json.loads(html_.unescape(found.group(1)))]


def overlapping_boxes(boxes, tolerance: float = 0.5) -> list[tuple[str, str]]:
    """The pairs of :func:`text_boxes` that overlap by more than ``tolerance`` pixels both ways."""
    out = []
    for i, (a, l1, t1, r1, b1) in enumerate(boxes):
        for b, l2, t2, r2, b2 in boxes[i + 1 :]:
            if min(r1, r2) - max(l1, l2) > tolerance and min(b1, b2) - max(t1, t2) > tolerance:
                out.append((a, b))
    return out
