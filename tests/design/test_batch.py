"""The batch engine: cases from a base × overrides, a resumable store keyed by the resolved case, the same
table from local processes and from a real Dask scheduler/worker pair on loopback."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from hydro.design import batch
from hydro.design.scenario_api import BENCHMARK
from hydro.design.verdict import VERDICTS


@pytest.fixture(scope="module")
def base() -> dict[str, Any]:
    mapping = batch.load_base(BENCHMARK)
    mapping["duration"] = 1.0  # short runs: the engine is under test, not the physics
    return mapping


def test_overrides_set_dotted_keys_and_bad_ones_are_refused_with_the_key(base: dict[str, Any]) -> None:
    case = batch.make_case(base, {"plate.k_e": 7000.0, "modifier.parameters.gamma_1": 4.0})
    assert case.mapping["plate"]["k_e"] == 7000.0
    assert case.mapping["modifier"]["parameters"]["gamma_1"] == 4.0
    assert base["plate"]["k_e"] == 70000.0  # the base is not touched
    with pytest.raises(ValueError, match=r"plate.k_e must be >= 0"):
        batch.make_case(base, {"plate.k_e": -5.0})
    with pytest.raises(ValueError, match=r"unknown parameters \['nonsense'\]"):
        batch.make_case(base, {"modifier.parameters.nonsense": 1.0})
    with pytest.raises(ValueError, match="KEY=VALUE"):
        batch.parse_assignment("plate.k_e")
    assert batch.parse_assignment("modifier.parameters.gamma=1e-4") == ("modifier.parameters.gamma", 1e-4)
    assert batch.parse_assignment("plant.start=gap_7cm") == ("plant.start", "gap_7cm")


def test_the_key_is_the_resolved_case(base: dict[str, Any]) -> None:
    a = batch.make_case(base, {"plate.k_e": 7000.0})
    b = batch.make_case(base, {"plate.k_e": 7000})  # the same resolved scenario, written differently
    c = batch.make_case(base, {"plate.k_e": 7000.5})
    # the modifier's default written out is the same resolved case as leaving it to the defaults file
    d = batch.make_case(base, {"plate.k_e": 7000.0, "modifier.parameters.gamma_2": 1.0})
    assert a.key == b.key == d.key
    assert a.key != c.key


def test_a_grid_runs_once_and_resumes_without_rerunning(base: dict[str, Any], tmp_path: Path) -> None:
    cases = batch.grid_cases(base, {"plate.k_e": [7000.0, 70000.0], "plant.start": ["touching", "gap_7cm"]})
    assert len(cases) == 4
    ran: list[str] = []
    rows = batch.run_batch(
        cases[:3], tmp_path, workers=2, progress=False, on_row=lambda r: ran.append(r["key"])
    )
    assert sorted(ran) == sorted(c.key for c in cases[:3])
    # a crash mid-write leaves a cut line: it is skipped, the case it belonged to would simply run again
    with (tmp_path / batch.STORE_NAME).open("a") as stream:
        stream.write('{"key": "cut sho')
    ran.clear()
    again = batch.run_batch(cases, tmp_path, workers=2, progress=False, on_row=lambda r: ran.append(r["key"]))
    assert ran == [cases[3].key]  # only the new case ran
    assert batch.without_timing(again[:3]) == batch.without_timing(rows)
    assert [r["overrides"] for r in again] == [dict(c.overrides) for c in cases]
    for row in again:
        assert row["verdict"] in VERDICTS
        assert set(row["metrics"]) >= {
            "steady_state_error_n",
            "overshoot_n",
            "settling_time_s",
            "hunting_amplitude_n",
            "peak_force_n",
            "time_to_contact_s",
        }
    csv_path, json_path = batch.write_table(again, tmp_path)
    lines = csv_path.read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("plate.k_e,plant.start,modifier,")
    assert len(json.loads(json_path.read_text())) == 4


def test_an_infeasible_start_is_a_row_with_the_reason(base: dict[str, Any], tmp_path: Path) -> None:
    # 3 cm into 10^6 N/m is 30 kN: the shoulder cannot hold that with the supply pressure
    case = batch.make_case(base, {"plate.k_e": 1.0e6, "plant.start": "penetrated_3cm"})
    (row,) = batch.run_batch([case], tmp_path, workers=1, progress=False)
    assert row["verdict"] == "infeasible"
    assert "supply" in row["reason"]


# ------------------------------------------------------------------------------------ dask on loopback
def _wait_for(path: Path, proc: subprocess.Popen[bytes], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not path.is_file():
        if proc.poll() is not None:
            raise AssertionError(f"{proc.args!r} exited with {proc.returncode}")
        if time.monotonic() > deadline:
            raise AssertionError(f"no {path} after {timeout} s")
        time.sleep(0.1)


@pytest.fixture()
def dask_cluster(tmp_path: Path, stop_process: Callable[[Any], None]) -> Iterator[tuple[str, list[int]]]:
    """A real ``dask scheduler`` and ``dask worker`` process pair on 127.0.0.1 → (address, worker pids)."""
    from distributed import Client

    dask = str(Path(sys.executable).with_name("dask"))
    info = tmp_path / "scheduler.json"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    common = {
        "stdout": subprocess.DEVNULL,
        "stderr": subprocess.DEVNULL,
        "env": env,
        "start_new_session": True,
    }
    scheduler = subprocess.Popen(
        [
            dask,
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(info),
        ],
        **common,
    )
    worker = None
    try:
        _wait_for(info, scheduler, 120.0)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen(
            [
                dask,
                "worker",
                address,
                "--host",
                "127.0.0.1",
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
                "--no-nanny",
            ],
            **common,
        )
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(1, timeout=120)
            pids = list(client.run(os.getpid).values())
        yield address, pids
    finally:
        if worker is not None:
            stop_process(worker)
        stop_process(scheduler)


def test_a_dask_cluster_gives_the_same_table_as_local_processes(
    base: dict[str, Any], tmp_path: Path, dask_cluster: tuple[str, list[int]]
) -> None:
    address, worker_pids = dask_cluster
    cases = batch.grid_cases(
        base,
        {"modifier": [{"name": "integral"}, {"name": "direct_adaptive"}], "plate.k_e": [7000.0, 140000.0]},
    )
    local = batch.run_batch(cases, tmp_path / "local", workers=2, progress=False)
    remote = batch.run_batch(cases, tmp_path / "dask", scheduler=address, progress=False)
    assert {r["timing"]["pid"] for r in remote} <= set(worker_pids)  # they really ran on the worker
    assert not {r["timing"]["pid"] for r in local} & set(worker_pids)
    assert batch.without_timing(remote) == batch.without_timing(local)  # bit for bit: floats from JSON


def test_an_unreachable_scheduler_is_one_clear_error(base: dict[str, Any], tmp_path: Path) -> None:
    import socket

    with socket.socket() as sock:  # a loopback port nobody listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    case = batch.make_case(base)
    with pytest.raises(ValueError, match="cannot reach a Dask scheduler"):
        batch.run_batch(
            [case], tmp_path, scheduler=f"tcp://127.0.0.1:{port}", progress=False, connect_timeout=3.0
        )


def test_hydro_batch_runs_a_grid_from_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hydro.cli import main

    argv = [
        "batch",
        "--base",
        str(BENCHMARK),
        "--grid",
        "plate.k_e=7000,70000",
        "--set",
        "duration=1",
        "--out",
        str(tmp_path),
        "--workers",
        "1",
        "--no-progress",
    ]
    assert main(argv) == 0
    assert "2 cases:" in capsys.readouterr().out
    lines = (tmp_path / "results.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[0].startswith("plate.k_e,modifier,")
    assert main(["batch", "--grid", "plate.k_e=1", "--out", str(tmp_path)]) == 2  # --grid needs --base
    assert "--grid needs --base" in capsys.readouterr().err
