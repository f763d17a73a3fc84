"""``hydro run --graph --live``: a lockstep graph served over Foxglove's WebSocket protocol to a real client
and to the page in headless Chromium, its force trace the same bit for bit as without them (docs/live.md)."""

from __future__ import annotations

import asyncio
import socket
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from conftest import DEADLINE_S
from foxglove_client import refused, watch
from headless_page import Page, available
from mcap_ros2._dynamic import generate_dynamic

from hydro.bag import raw_stamp_ns, read_bag
from hydro.graph.run import GraphRun, result_from_bag, run_graph
from hydro.plant import frames
from hydro.plant.kinematics import forward_kinematics
from hydro.plant.params import load_params
from hydro.scenario.spec import load_scenario

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
DURATION_S = 10.0
RATE = 50.0  #: the live node's default: the chain's per-sample topics at 50/s of sample time (500/s at 2 ms)
PER_SAMPLE = (
    "/joint_states", "/force_torque_sensor_broadcaster/wrench", "/valve_command", "/environment_estimate",
)  # fmt: skip
SUBSCRIBED = {*PER_SAMPLE, "/safety_state", "/tf"}
ADVERTISED = {*SUBSCRIBED, "/task_reference", "/position_reference", "/joint_setpoint", "/robot_description"}
#: the page's colours (hydro_bringup/live/index.html): force, set-point
FORCE_RGB, SETPOINT_RGB = (214, 39, 40), (31, 95, 191)
#: how long the graph may take to publish its topics: the runner's own limit for the run (a cold compile
#: cache on a loaded machine took 160 s before the driver's first sample)
START_DEADLINE_S = 120.0 + 20.0 * DURATION_S


def _scenario(tmp_path: Path) -> Path:
    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"] = DURATION_S
    path = tmp_path / "benchmark_10s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _free_port_pair() -> int:
    """A port p with p and p + 1 free now (the server's and the page's)."""
    for _ in range(100):
        with socket.socket() as a:
            a.bind(("127.0.0.1", 0))
            port = a.getsockname()[1]
            with socket.socket() as b:
                try:
                    b.bind(("127.0.0.1", port + 1))
                except OSError:
                    continue
        if port < 65534:
            return int(port)
    raise AssertionError("no two free ports side by side")


def _pixels(png: Path, rgb: tuple[int, int, int]) -> tuple[int, int]:
    """How many pixels of ``png`` are of colour ``rgb`` (±40 per channel), and how many columns hold one."""
    from matplotlib.image import imread

    image = (imread(png)[:, :, :3] * 255.0).astype(int)
    mask = np.all(np.abs(image - np.array(rgb)) <= 40, axis=2)
    return int(mask.sum()), int(mask.any(axis=0).sum())


def test_a_live_lockstep_graph_serves_foxglove_clients_and_the_page_and_computes_the_same(
    tmp_path: Path,
) -> None:
    if not available():
        pytest.fail("Debian's chromium is missing: scripts/setup installs it (apt-get install chromium)")
    path = _scenario(tmp_path)
    port = _free_port_pair()
    url = f"ws://127.0.0.1:{port}"
    runs: dict[str, Any] = {}

    def run_live() -> None:
        try:
            runs["live"] = run_graph(path, "lockstep", bag=tmp_path / "live", live=f"127.0.0.1:{port}")
        except BaseException as exc:  # handed to the test's thread
            runs["error"] = exc

    graph = threading.Thread(target=run_live, name="live-graph")
    graph.start()

    async def clients() -> tuple[Any, str, Any, Path]:
        page = Page(tmp_path / "chromium-profile")
        try:
            subscribed = asyncio.Event()
            session = asyncio.create_task(
                watch(url, SUBSCRIBED, START_DEADLINE_S, lambda: not graph.is_alive(), subscribed.set)
            )
            waiting = asyncio.create_task(subscribed.wait())
            first = asyncio.FIRST_COMPLETED
            await asyncio.wait({session, waiting}, timeout=START_DEADLINE_S, return_when=first)
            if session.done():
                session.result()  # its error
            assert subscribed.is_set(), f"the client never subscribed; the graph: {runs.get('error')}"
            refusal = await refused(url, ("foxglove.websocket.v1",))
            await page.open(f"http://127.0.0.1:{port + 1}/", DEADLINE_S)
            shown = await page.wait_for(
                "window.hydroLive && window.hydroLive.samples >= 50 && window.hydroLive.setpoints >= 50"
                " && window.hydroLive.safety !== null && JSON.stringify(window.hydroLive)",
                DEADLINE_S,
            )
            png = await page.screenshot(tmp_path / "live_page.png")
            return await session, refusal, shown, png
        finally:
            await page.close()

    try:
        session, refusal, shown, png = asyncio.run(clients())
    finally:
        graph.join(timeout=600)
    assert "error" not in runs, runs.get("error")
    live: GraphRun = runs["live"]
    print(f"page screenshot: {png}")

    # the protocol: the SDK's subprotocol, every chain topic advertised with its ros2msg schema
    assert session.subprotocol == "foxglove.sdk.v1"
    assert refusal == "refused: HTTP 400"  # foxglove-sdk 0.30 speaks no foxglove.websocket.v1 (docs/live.md)
    assert session.server_info["capabilities"] == []  # read-only: no publishing, parameters, services
    assert set(session.channels) >= ADVERTISED, sorted(ADVERTISED - set(session.channels))
    decoders = {}
    for topic in SUBSCRIBED:
        channel = session.channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg")
        decoders[topic] = generate_dynamic(channel["schemaName"], channel["schema"])[channel["schemaName"]]

    # what arrived: the bag's very bytes, decoded with the advertised schemas, ≥ 95 % of the 50/s samples
    bag: dict[str, dict[int, bytes]] = {}
    tf_messages: set[bytes] = set()
    for m in read_bag(live.bag):
        if m.topic in PER_SAMPLE:
            bag.setdefault(m.topic, {}).setdefault(raw_stamp_ns(m.raw), m.raw)
        elif m.topic == "/tf":
            tf_messages.add(m.raw)
    received: dict[str, list[Any]] = {t: [] for t in SUBSCRIBED}
    for r in session.messages:
        received[r.topic].append(r)
    interval = round(1e9 / RATE)
    last = max(bag["/joint_states"])
    for topic in PER_SAMPLE:
        stamps = []
        for r in received[topic]:
            message = decoders[topic](r.payload)
            stamp = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
            assert r.log_time_ns == stamp
            assert r.payload == bag[topic][stamp], f"{topic} at {stamp}: not what crossed the middleware"
            stamps.append(stamp)
        assert stamps, f"nothing received on {topic}"
        slots = {s // interval for s in bag[topic] if min(stamps) <= s <= last}
        covered = {s // interval for s in stamps} & slots
        assert len(covered) >= 0.95 * len(slots), f"{topic}: {len(covered)} of {len(slots)} samples at 50/s"
    wrench = decoders["/force_torque_sensor_broadcaster/wrench"](received[PER_SAMPLE[1]][-1].payload)
    assert wrench.header.frame_id == frames.SENSOR_FRAME and wrench.wrench.force.z > 500.0  # pressing
    assert received["/safety_state"], "the safety state in force was not handed to the client"
    assert not decoders["/safety_state"](received["/safety_state"][-1].payload).latched

    # /tf: the robot_state node's, as recorded; its tool frame where the joint states put the tool
    assert received["/tf"] and all(r.payload in tf_messages for r in received["/tf"])
    params = load_params()
    joints = {raw_stamp_ns(raw): raw for raw in bag["/joint_states"].values()}
    decode_joints = decoders["/joint_states"]
    checked = 0
    for r in received["/tf"][-20:]:
        tf = decoders["/tf"](r.payload)
        assert [t.child_frame_id for t in tf.transforms] == list(frames.FRAMES[1:])
        header = tf.transforms[0].header
        stamp = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
        if stamp not in joints:
            continue
        transforms = []
        for t in tf.transforms:
            move, turn = t.transform.translation, t.transform.rotation
            pose = (move.x, move.y, move.z), (turn.x, turn.y, turn.z, turn.w)
            transforms.append(frames.Transform(t.header.frame_id, t.child_frame_id, *pose))
        tool, _ = frames.compose(transforms, frames.TOOL_FRAME)
        q = np.array(decode_joints(joints[stamp]).position)
        assert np.allclose(tool, forward_kinematics(q, params.a2), atol=1e-12)
        checked += 1
    assert checked > 0

    # the page: it plotted the force against its set-point (pixels of both colours across the plot)
    assert shown, "the page showed fewer than 50 force samples"
    force_pixels, force_columns = _pixels(png, FORCE_RGB)
    setpoint_pixels, setpoint_columns = _pixels(png, SETPOINT_RGB)
    assert force_pixels > 500 and force_columns > 300, (force_pixels, force_columns, png)
    assert setpoint_pixels > 300 and setpoint_columns > 300, (setpoint_pixels, setpoint_columns, png)

    # and the chain computed what it computes with no viewer, bit for bit
    plain = run_graph(path, "lockstep", bag=tmp_path / "plain")
    scenario = load_scenario(path)
    with_view, without = result_from_bag(live.bag, scenario), result_from_bag(plain.bag, scenario)
    assert len(with_view.t) == len(without.t) == scenario.n_steps
    assert np.array_equal(with_view.f, without.f) and np.array_equal(with_view.u, without.u)
    assert live.missing == {} and plain.missing == {}
