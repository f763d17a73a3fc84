"""A Foxglove WebSocket client, written from the protocol (tests/ros/test_live.py): the handshake with a
subprotocol, ``serverInfo``, ``advertise``, ``subscribe`` and the binary message frames
(opcode 0x01, subscription id u32, log time u64, payload; little-endian).

It offers ``foxglove.sdk.v1`` and ``foxglove.websocket.v1``, as Foxglove's app does, and records which one
the server chose. Decoding is left to the caller: the advertised ``ros2msg`` schema is kept per channel.
"""

from __future__ import annotations

import asyncio
import json
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import websockets

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
MESSAGE_DATA = 0x01


@dataclass
class Received:
    topic: str
    log_time_ns: int
    payload: bytes


@dataclass
class Session:
    subprotocol: str | None = None
    server_info: dict[str, Any] = field(default_factory=dict)
    channels: dict[str, dict[str, Any]] = field(default_factory=dict)  #: topic → the advertised channel
    messages: list[Received] = field(default_factory=list)
    statuses: list[dict[str, Any]] = field(default_factory=list)


async def connect(url: str, deadline_s: float, subprotocols: tuple[str, ...] = SUBPROTOCOLS) -> Any:
    """Connect to ``url`` (again and again while the server is not up yet) within ``deadline_s``."""
    until = time.monotonic() + deadline_s
    while True:
        try:
            return await websockets.connect(url, subprotocols=list(subprotocols), max_size=None)  # type: ignore[arg-type]
        except OSError:
            if time.monotonic() > until:
                raise
            await asyncio.sleep(0.1)


async def watch(
    url: str,
    wanted: set[str],
    deadline_s: float,
    done: Callable[[], bool],
    on_subscribed: Callable[[], None] = lambda: None,
) -> Session:
    """Connect, wait until every topic of ``wanted`` is advertised, subscribe to them and take every message
    until the server closes the connection or ``done()`` says the run is over."""
    session = Session()
    ws = await connect(url, deadline_s)
    session.subprotocol = ws.subprotocol
    subscribed: dict[int, str] = {}
    until = time.monotonic() + deadline_s
    try:
        while True:
            try:
                frame = await asyncio.wait_for(ws.recv(), 0.5)
            except TimeoutError:
                if done():
                    break
                if not subscribed and time.monotonic() > until:
                    raise AssertionError(
                        f"not advertised within {deadline_s} s: {sorted(wanted - set(session.channels))}"
                    ) from None
                continue
            if isinstance(frame, str):
                message = json.loads(frame)
                if message["op"] == "serverInfo":
                    session.server_info = message
                elif message["op"] == "advertise":
                    for channel in message["channels"]:
                        session.channels[channel["topic"]] = channel
                    if not subscribed and wanted <= set(session.channels):
                        requests = []
                        for i, topic in enumerate(sorted(wanted), start=1):
                            subscribed[i] = topic
                            requests.append({"id": i, "channelId": session.channels[topic]["id"]})
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": requests}))
                        on_subscribed()
                elif message["op"] == "status":
                    session.statuses.append(message)
                continue
            if frame[0] != MESSAGE_DATA:
                continue
            subscription, log_time = struct.unpack_from("<IQ", frame, 1)
            session.messages.append(Received(subscribed[subscription], log_time, bytes(frame[13:])))
    except websockets.ConnectionClosed:
        pass
    finally:
        await ws.close()
    return session


async def refused(url: str, subprotocols: tuple[str, ...]) -> str:
    """How the server answers a client offering only ``subprotocols``: 'accepted <protocol>' or the error."""
    try:
        ws = await websockets.connect(url, subprotocols=list(subprotocols))  # type: ignore[arg-type]
    except websockets.InvalidStatus as exc:
        return f"refused: HTTP {exc.response.status_code}"
    await ws.close()
    return f"accepted {ws.subprotocol}"
