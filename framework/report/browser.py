"""A page in the system's headless Chromium, driven over the DevTools protocol: what the console
said, and screenshots of elements. Used to check ``tripod report`` pages in a real browser.

``python -m framework.report.browser report.html`` prints the console errors and the number of
colours in each plot; exit 1 on an error or a blank plot.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

BINARIES = ("chromium", "chromium-browser", "google-chrome")


def find_chromium() -> str | None:
    for name in BINARIES:
        path = shutil.which(name)
        if path:
            return path
    return None


class Browser:
    """One headless Chromium with one page; ``with Browser() as b: b.open(path)``."""

    def __init__(self, width: int = 1400, height: int = 1000, binary: str | None = None) -> None:
        from websockets.sync.client import connect

        binary = binary or find_chromium()
        if binary is None:
            raise RuntimeError("no chromium on PATH (Debian: apt-get install -y chromium)")
        self.profile = tempfile.mkdtemp(prefix="tripod-chromium-")
        self.proc = subprocess.Popen(
            [binary, "--headless=new", "--no-sandbox", "--no-first-run", "--no-default-browser-check",
             "--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--remote-debugging-port=0",
             f"--user-data-dir={self.profile}", f"--window-size={width},{height}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port = self._port()
        pages = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10).read())
        url = next(p["webSocketDebuggerUrl"] for p in pages if p.get("type") == "page")
        self._ws_context = connect(url, max_size=None, open_timeout=10)
        self.ws = self._ws_context.__enter__()
        self.next_id, self.events = 0, []
        for domain in ("Runtime", "Log", "Page"):
            self.call(f"{domain}.enable")

    def _port(self, timeout: float = 20.0) -> int:
        f = Path(self.profile) / "DevToolsActivePort"
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if f.exists() and f.read_text().strip():
                return int(f.read_text().split()[0])
            if self.proc.poll() is not None:
                raise RuntimeError(f"chromium exited with code {self.proc.returncode}")
            time.sleep(0.05)
        raise RuntimeError("chromium did not open its DevTools port")

    def call(self, method: str, timeout: float = 60.0, **params) -> dict:
        self.next_id += 1
        me = self.next_id
        self.ws.send(json.dumps({"id": me, "method": method, "params": params}))
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            msg = json.loads(self.ws.recv(timeout=timeout))
            if msg.get("id") == me:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            if "method" in msg:
                self.events.append(msg)
        raise TimeoutError(method)

    def evaluate(self, expression: str, timeout: float = 60.0):
        r = self.call("Runtime.evaluate", timeout=timeout, expression=expression, returnByValue=True,
                      awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression[:60]}...: {r['exceptionDetails'].get('text')}")
        return r["result"].get("value")

    def open(self, path: str | Path, ready: str = "true", timeout: float = 90.0) -> None:
        """Load a file and wait until the JavaScript expression ``ready`` is true."""
        self.call("Page.navigate", url=Path(path).resolve().as_uri())
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if self.evaluate(f"document.readyState === 'complete' && ({ready})"):
                return
            time.sleep(0.2)
        raise TimeoutError(f"{path}: not ready after {timeout} s")

    def errors(self) -> list[str]:
        """Console errors, uncaught exceptions and error log entries so far."""
        self.call("Runtime.evaluate", expression="0")  # flush pending events
        out = []
        for e in self.events:
            m, p = e["method"], e.get("params", {})
            if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append("console: " + " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
            elif m == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                out.append("exception: " + str(d.get("exception", {}).get("description") or d.get("text")))
            elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                out.append("log: " + p["entry"].get("text", ""))
        return out

    def screenshot(self, selector: str) -> bytes:
        """PNG of the first element matching ``selector`` (scrolled into view first)."""
        import base64

        rect = self.evaluate(
            f"(function () {{ var e = document.querySelector({json.dumps(selector)}); e.scrollIntoView(); "
            "var r = e.getBoundingClientRect(); return {x: r.left + window.scrollX, y: r.top + window.scrollY, "
            "w: r.width, h: r.height}; })()")
        time.sleep(0.3)  # a frame for WebGL after the scroll
        clip = {"x": rect["x"], "y": rect["y"], "width": rect["w"], "height": rect["h"], "scale": 1}
        return base64.b64decode(self.call("Page.captureScreenshot", format="png", clip=clip)["data"])

    def close(self) -> None:
        try:
            self._ws_context.__exit__(None, None, None)
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
            shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


#: true once every plotly div on the page has been drawn
PLOTS_READY = ("Array.prototype.every.call(document.querySelectorAll('.js-plotly-plot'), "
               "function (d) { return !!d._fullLayout && !!d.querySelector('.main-svg'); })")


def colours(png: bytes) -> int:
    """Distinct colours of a PNG."""
    import io

    import numpy as np
    from PIL import Image

    a = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).reshape(-1, 3)
    return len(np.unique(a, axis=0))


def check_page(path: str | Path) -> dict:
    """Console errors of a report page and the colour count of each of its plots."""
    with Browser() as b:
        b.open(path, ready=PLOTS_READY)
        time.sleep(1.0)  # WebGL scenes draw after the layout
        ids = b.evaluate("Array.prototype.map.call(document.querySelectorAll('.js-plotly-plot'), function (d) { return d.id; })")
        shots = {i: colours(b.screenshot(f"#{i}")) for i in ids}
        return {"errors": b.errors(), "plots": shots}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    r = check_page(argv[0])
    for e in r["errors"]:
        print(e)
    for i, n in r["plots"].items():
        print(f"{i}: {n} colours")
    return 1 if r["errors"] or any(n <= 1 for n in r["plots"].values()) else 0


if __name__ == "__main__":
    sys.exit(main())
