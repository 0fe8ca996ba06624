"""A headless Chromium driven over the DevTools protocol (stdlib only: a minimal WebSocket
client), for tests that look at the MLflow UI as a person would: open a page, wait for text,
click an element by its text, take a screenshot."""

from __future__ import annotations

import base64
import contextlib
import http.client
import json
import os
import re
import shutil
import socket
import struct
import subprocess
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

from registry_helpers import stop_group

__all__ = ["Browser", "find_chromium", "headless_chromium"]


def find_chromium() -> str | None:
    """Debian's ``chromium`` (or another Chrome) on PATH, else None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        if path := shutil.which(name):
            return path
    return None


class _WebSocket:
    """Just enough of RFC 6455 for the DevTools protocol: masked text frames out, frames in."""

    def __init__(self, url: str, timeout: float = 30.0) -> None:
        parts = urlsplit(url)
        self.sock = socket.create_connection((parts.hostname, parts.port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            (
                f"GET {parts.path} HTTP/1.1\r\nHost: {parts.netloc}\r\nUpgrade: websocket\r\n"
                f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                "Sec-WebSocket-Version: 13\r\n\r\n"
            ).encode()
        )
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("DevTools closed the WebSocket handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise ConnectionError(f"DevTools refused the WebSocket: {head[:200]!r}")
        self.buf = head.split(b"\r\n\r\n", 1)[1]

    def send(self, text: str) -> None:
        data = text.encode()
        n = len(data)
        hdr = bytes([0x81])
        if n < 126:
            hdr += bytes([0x80 | n])
        elif n < 1 << 16:
            hdr += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            hdr += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(hdr + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _read(self, n: int) -> bytes:
        while len(self.buf) < n:
            chunk = self.sock.recv(1 << 16)
            if not chunk:
                raise ConnectionError("DevTools closed the WebSocket")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self) -> str:
        message = b""
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            payload = self._read(n)
            op = b0 & 0x0F
            if op == 0x8:
                raise ConnectionError("DevTools closed the WebSocket")
            if op in (0x9, 0xA):  # ping/pong: ignore
                continue
            message += payload
            if b0 & 0x80:
                return message.decode("utf-8", "replace")


class Browser:
    """One page of a headless Chromium (see :func:`headless_chromium`)."""

    def __init__(self, ws_url: str) -> None:
        self.ws = _WebSocket(ws_url)
        self.next_id = 0

    def call(self, method: str, **params) -> dict:
        """One DevTools command; its result (events in between are skipped)."""
        self.next_id += 1
        mid = self.next_id
        self.ws.send(json.dumps({"id": mid, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"DevTools {method}: {msg['error']}")
                return msg.get("result", {})

    def goto(self, url: str) -> None:
        """Navigate (a JS app: wait for text with :meth:`wait_text` afterwards)."""
        self.call("Page.navigate", url=url)

    def eval(self, expression: str):
        """The value of a JS expression in the page."""
        res = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return res.get("result", {}).get("value")

    def text(self) -> str:
        """The page's visible text."""
        return self.eval("document.body ? document.body.innerText : ''") or ""

    def wait_text(self, *needles: str, timeout: float = 60.0) -> str:
        """Poll the page until every needle is in its text; the text (AssertionError naming
        the missing ones on timeout)."""
        t0 = time.monotonic()
        while True:
            text = self.text()
            missing = [n for n in needles if n not in text]
            if not missing:
                return text
            if time.monotonic() - t0 > timeout:
                shown = re.sub(r"\s+", " ", text)[:1500]
                raise AssertionError(f"page lacks {missing} after {timeout:.0f} s; shows: {shown}")
            time.sleep(0.5)

    def click_text(self, label: str, timeout: float = 30.0) -> None:
        """Click the innermost visible element whose own text is exactly ``label``."""
        js = f"""(() => {{
          const want = {json.dumps(label)};
          const els = [...document.querySelectorAll('body *')].filter(e =>
            e.offsetParent !== null && e.textContent.trim() === want &&
            ![...e.children].some(c => c.textContent.trim() === want));
          if (!els.length) return false;
          els[0].scrollIntoView(); els[0].click(); return true; }})()"""
        t0 = time.monotonic()
        while not self.eval(js):
            if time.monotonic() - t0 > timeout:
                raise AssertionError(f"no clickable {label!r} on the page after {timeout:.0f} s")
            time.sleep(0.5)

    def screenshot(self, path: str | Path) -> Path:
        """Save a PNG of the viewport."""
        data = self.call("Page.captureScreenshot", format="png")["data"]
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data))
        return path


@contextlib.contextmanager
def headless_chromium(exe: str, width: int = 1500, height: int = 1000) -> Iterator[Browser]:
    """Start Chromium headless on a private profile; yield a Browser on its first page; stop
    it (its whole process group)."""
    profile = tempfile.mkdtemp(prefix="vinet-chromium-")
    cmd = [
        exe,
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--no-first-run",
        "--no-default-browser-check",
        "--remote-debugging-port=0",
        "--remote-debugging-address=127.0.0.1",
        f"--user-data-dir={profile}",
        f"--window-size={width},{height}",
        "about:blank",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        port = None
        t0 = time.monotonic()
        while port is None and time.monotonic() - t0 < 60:
            line = proc.stderr.readline()
            if not line and proc.poll() is not None:
                raise RuntimeError(f"{exe} exited with {proc.returncode} before DevTools started")
            m = re.search(r"DevTools listening on ws://127\.0\.0\.1:(\d+)/", line)
            port = int(m.group(1)) if m else None
        if port is None:
            raise RuntimeError(f"{exe}: DevTools did not start in 60 s")
        # keep reading its log, or a full pipe would stall the browser
        threading.Thread(target=proc.stderr.read, daemon=True).start()
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        conn.request("GET", "/json/list")
        pages = [t for t in json.loads(conn.getresponse().read()) if t.get("type") == "page"]
        browser = Browser(pages[0]["webSocketDebuggerUrl"])
        browser.call("Page.enable")
        yield browser
    finally:
        stop_group(proc, 10)
        shutil.rmtree(profile, ignore_errors=True)
