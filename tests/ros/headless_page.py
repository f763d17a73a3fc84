"""A page in headless Chromium (Debian's ``chromium``), driven over the DevTools protocol: open a URL, wait
for a JavaScript condition, take a screenshot (tests/ros/test_live.py)."""

from __future__ import annotations

import asyncio
import base64
import itertools
import json
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path
from typing import Any

import websockets

CHROMIUM = "chromium"


def available() -> bool:
    return shutil.which(CHROMIUM) is not None


class Page:
    """One headless Chromium with one tab, its profile in ``profile``; ``close()`` ends the browser."""

    def __init__(self, profile: Path, size: tuple[int, int] = (1000, 560)) -> None:
        profile.mkdir(parents=True, exist_ok=True)
        self.browser = subprocess.Popen(
            [
                CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                "--disable-extensions", "--disable-background-networking", f"--user-data-dir={profile}",
                "--remote-debugging-port=0", f"--window-size={size[0]},{size[1]}", "about:blank",
            ],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        self._profile = profile
        self._ids = itertools.count(1)
        self._ws: Any = None

    async def open(self, url: str, deadline_s: float) -> None:
        """Attach to the browser's tab (once it is up) and navigate it to ``url``."""
        until = time.monotonic() + deadline_s
        port_file = self._profile / "DevToolsActivePort"
        while not port_file.exists() or not port_file.read_text().strip():
            if time.monotonic() > until or self.browser.poll() is not None:
                raise AssertionError(f"chromium did not start within {deadline_s} s ({self.browser.poll()})")
            await asyncio.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as answer:
                    targets = [t for t in json.load(answer) if t.get("type") == "page"]
                if targets:
                    break
            except OSError:
                pass
            if time.monotonic() > until:
                raise AssertionError("chromium offered no page to attach to")
            await asyncio.sleep(0.1)
        self._ws = await websockets.connect(targets[0]["webSocketDebuggerUrl"], max_size=None)
        await self.call("Page.enable")
        await self.call("Page.navigate", url=url)

    async def call(self, method: str, **params: Any) -> dict[str, Any]:
        """One DevTools command, its result (events in between are skipped)."""
        ident = next(self._ids)
        await self._ws.send(json.dumps({"id": ident, "method": method, "params": params}))
        while True:
            answer = json.loads(await self._ws.recv())
            if answer.get("id") == ident:
                if "error" in answer:
                    raise AssertionError(f"{method}: {answer['error']}")
                return answer.get("result", {})  # type: ignore[no-any-return]

    async def evaluate(self, expression: str) -> Any:
        result = await self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return result.get("result", {}).get("value")

    async def wait_for(self, expression: str, deadline_s: float) -> Any:
        """Evaluate ``expression`` until it is truthy (0.1 s apart), within ``deadline_s``; its last value."""
        until = time.monotonic() + deadline_s
        while True:
            value = await self.evaluate(expression)
            if value or time.monotonic() > until:
                return value
            await asyncio.sleep(0.1)

    async def screenshot(self, path: Path) -> Path:
        data = await self.call("Page.captureScreenshot", format="png")
        path.write_bytes(base64.b64decode(data["data"]))
        return path

    async def close(self) -> None:
        if self._ws is not None:
            await self._ws.close()
        self.browser.terminate()
        try:
            self.browser.wait(15)
        except subprocess.TimeoutExpired:
            self.browser.kill()
            self.browser.wait()
