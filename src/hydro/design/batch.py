"""The batch engine: many scenario runs in parallel, one table row per case, resumable.

A case is a base scenario mapping (a scenario file's YAML) with dotted-key overrides
(``plate.k_e=7000``, ``plant.start=gap_7cm``, ``modifier.parameters.gamma=1e-4``). Each case is resolved
(validated by the scenario loader, every default filled in) and keyed by the SHA-256 of the resolved scenario
together with the contents of the parameter files and the core's source (``fingerprint``): a case already
in the results store (``results.jsonl`` in the output folder, one JSON line per finished case, appended and
flushed as each case ends) is not run again, and a change of any input or of the code computing the result
gives a new key. A row holds the overrides, every force metric of :mod:`hydro.scenario.metrics`, the
verdict of :mod:`hydro.design.verdict` with its derived values, and the run's wall and CPU time (kept apart
under ``timing``: the only fields that differ between two runs of a case).

Where the cases run: this process (``workers=1``), a pool of local processes (``workers=N``), or a Dask
distributed cluster (``scheduler="tcp://host:port"``); every worker runs :func:`run_case` on the resolved
mapping, a deterministic function of it, so the table is the same either way.
"""

from __future__ import annotations

import atexit
import contextlib
import copy
import csv
import dataclasses
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from functools import cache, cached_property
from pathlib import Path
from typing import Any

import yaml
from tqdm import tqdm  # type: ignore[import-untyped]

from hydro.design import scenario_api
from hydro.design.verdict import judge
from hydro.modifiers.registry import DEFAULTS_PATH

Row = dict[str, Any]
#: Row fields that are not deterministic (excluded from table comparisons).
TIMING = "timing"
STORE_NAME = "results.jsonl"
#: Bump when the meaning of a stored row changes without a source change the fingerprint would see.
ROW_FORMAT = 1


# ----------------------------------------------------------------------------------------------- cases
@dataclass(frozen=True)
class Case:
    """One run: the resolved scenario mapping and the overrides that made it (shown in the table)."""

    mapping: Mapping[str, Any]
    overrides: Mapping[str, Any] = field(default_factory=dict)

    @cached_property
    def key(self) -> str:
        """The case's key in the results store (:func:`case_key` of its mapping)."""
        return case_key(self.mapping)


def parse_value(text: str) -> Any:
    """A ``--set`` value: int, float (``1e-4`` too), else YAML (``true``, ``[1, 2]``, ``gap_7cm``)."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return yaml.safe_load(text)


def parse_assignment(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` → (dotted key, value); refused with the rule if malformed."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"--set takes KEY=VALUE, a dotted scenario key (e.g. plate.k_e=7000), got {text!r}")
    return key.strip(), parse_value(value.strip())


def with_overrides(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """A deep copy of ``base`` with each dotted key set (missing sections created)."""
    out: dict[str, Any] = copy.deepcopy(dict(base))
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node = out
        for i, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                where = ".".join(parts[: i + 1])
                raise ValueError(f"override {dotted}: {where} is {child!r}, not a mapping")
            node = child
        node[parts[-1]] = copy.deepcopy(value)
    return out


def load_base(path: str | Path) -> dict[str, Any]:
    """A scenario file as a plain mapping, validated, with ``plant.params`` made absolute."""
    file = Path(path)
    try:
        raw = yaml.safe_load(file.read_text(encoding="utf-8"))
    except OSError as error:
        raise ValueError(f"scenario {str(file)!r}: cannot read ({error.strerror})") from error
    except yaml.YAMLError as error:
        raise ValueError(f"scenario {str(file)!r}: not valid YAML ({error})") from error
    if not isinstance(raw, dict):
        raise ValueError(f"scenario {str(file)!r} must be a mapping")
    plant = raw.get("plant")
    if isinstance(plant, dict) and plant.get("params") is not None:
        params = Path(str(plant["params"]))
        plant["params"] = str(params if params.is_absolute() else (file.parent / params).resolve())
    scenario_api.scenario_from_mapping(raw)
    return raw


def make_case(base: Mapping[str, Any], overrides: Mapping[str, Any] | None = None) -> Case:
    """The case ``base`` + ``overrides``, validated now (a bad override is refused before anything runs)."""
    overrides = dict(overrides or {})
    mapping = with_overrides(base, overrides)
    try:
        scenario_api.scenario_from_mapping(mapping)
    except ValueError as error:
        shown = ", ".join(f"{k}={v}" for k, v in overrides.items())
        raise ValueError(f"case {shown or '(base)'}: {error}") from error
    return Case(mapping, overrides)


def grid_cases(base: Mapping[str, Any], grid: Mapping[str, Sequence[Any]]) -> list[Case]:
    """The cartesian product of ``grid`` (dotted key → values) applied to ``base``, first key outermost."""
    keys = list(grid)
    return [
        make_case(base, dict(zip(keys, values, strict=True)))
        for values in itertools.product(*(grid[k] for k in keys))
    ]


# ------------------------------------------------------------------------------------------------ keys
def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return {"path": str(value), "sha256": hashlib.sha256(value.read_bytes()).hexdigest()}
    if isinstance(value, float):
        return repr(value)  # exact
    return value


@cache
def fingerprint() -> str:
    """Return a SHA-256 over the core's source and parameter files (``src/hydro/**/*.py|yaml``).

    Hashed are the files that compute a row: everything but the design package's own maps, tuning,
    figures, reports and command line.
    """
    root = Path(__file__).resolve().parents[1]
    skip = {"map.py", "grid.py", "tune.py", "objective.py", "figures.py", "report.py", "cli.py", "phases.py"}
    digest = hashlib.sha256(f"row format {ROW_FORMAT}".encode())
    for path in sorted(root.rglob("*")):
        if path.suffix not in (".py", ".yaml") or "__pycache__" in path.parts:
            continue
        if path.parent.name == "design" and path.name in skip:
            continue
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def case_key(mapping: Mapping[str, Any]) -> str:
    """The store key of a resolved case: hash of the validated scenario, the files it reads and the code."""
    scenario = scenario_api.scenario_from_mapping(mapping)
    payload = {
        "scenario": _plain(scenario),
        "modifier_defaults": hashlib.sha256(DEFAULTS_PATH.read_bytes()).hexdigest(),
        "code": fingerprint(),
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


# ------------------------------------------------------------------------------------------------- run
def _clean(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "item"):  # numpy scalar
        return _clean(value.item())
    return value


def run_case(mapping: Mapping[str, Any]) -> Row:
    """Run one resolved case in this process → its row (without the overrides, which the caller adds)."""
    wall, cpu = time.perf_counter(), time.process_time()
    key = case_key(mapping)
    scenario = scenario_api.scenario_from_mapping(mapping)
    try:
        result = scenario_api.run_scenario(scenario)
    except ValueError as error:
        row: Row = {"key": key, "verdict": "infeasible", "reason": str(error), "metrics": {}}
    else:
        metrics = {k: _clean(v) for k, v in result.metrics().items()}
        judged = judge(scenario, result, metrics)
        row = {
            "key": key,
            "verdict": judged.pop("verdict"),
            "reason": judged.pop("reason"),
            "metrics": metrics,
            **{k: _clean(v) for k, v in judged.items()},
            "sensor_noise_n": float(result.sensor_noise),
        }
    row["f_r_n"] = scenario.task.force.value + (
        scenario.task.force.amplitude if scenario.task.force.kind == "step" else 0.0
    )
    row["k_e_n_per_m"] = scenario.plate.k_e
    row["start"] = scenario.plant.start
    row["modifier"] = scenario.modifier.name
    row[TIMING] = {
        "wall_s": time.perf_counter() - wall,
        "cpu_s": time.process_time() - cpu,
        "simulated_s": scenario.duration,
        "pid": os.getpid(),
    }
    return row


class ResultStore:
    """``results.jsonl`` in ``folder``: one row per finished case, keyed by :func:`case_key`."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.path = self.folder / STORE_NAME
        self.rows: dict[str, Row] = {}
        if self.path.is_file():
            for line in self.path.read_text(encoding="utf-8").splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line cut short by a crash: that case simply runs again
                if isinstance(row, dict) and "key" in row:
                    self.rows[row["key"]] = row

    def __contains__(self, key: str) -> bool:
        return key in self.rows

    def get(self, key: str) -> Row | None:
        """Return the stored row of ``key`` (None: not run yet)."""
        return self.rows.get(key)

    def put(self, row: Row) -> None:
        """Append ``row`` to ``results.jsonl`` (fsync'd, so a crash keeps it) and keep it under its key."""
        self.folder.mkdir(parents=True, exist_ok=True)
        with self.path.open("a", encoding="utf-8") as stream:
            stream.write(json.dumps(row, sort_keys=True) + "\n")
            stream.flush()
            os.fsync(stream.fileno())
        self.rows[row["key"]] = row


#: Local process pools by size, kept for the life of this process (a tuning run calls :func:`run_batch` once
#: per trial: a fresh pool each time would load the compiled kernels again in every worker).
_POOLS: dict[int, ProcessPoolExecutor] = {}


def warm_up(mappings: Iterable[Mapping[str, Any]]) -> None:
    """Run one control period of each scheme in ``mappings`` here, to load the compiled kernels.

    So the compiled kernels are loaded (or compiled) once in this process and forked workers inherit them
    instead of each loading its own.
    """
    seen: set[str] = set()
    for mapping in mappings:
        scenario = scenario_api.scenario_from_mapping(mapping)
        if scenario.modifier.name in seen:
            continue
        seen.add(scenario.modifier.name)
        with contextlib.suppress(ValueError):  # a start the plant refuses is reported by the case itself
            scenario_api.run_scenario(scenario.with_(duration=scenario.control_period))


def pending(cases: Iterable[Case], out: str | Path) -> list[Case]:
    """The cases not yet in ``out``'s store (each once)."""
    store = ResultStore(out)
    todo: dict[str, Case] = {}
    for case in cases:
        if case.key not in store:
            todo.setdefault(case.key, case)
    return list(todo.values())


def prepare(mappings: Sequence[Mapping[str, Any]], workers: int) -> None:
    """Make ready to run ``mappings`` locally now, not at the first case.

    That is the pool of ``workers`` processes started (the compiled kernels loaded, or compiled, once here
    and inherited), or with one worker the kernels loaded in this process.
    """
    if not mappings:
        return
    if workers <= 1:
        warm_up(mappings)
    else:
        _pool(workers, list(mappings))


def _pool(workers: int, mappings: list[Mapping[str, Any]]) -> ProcessPoolExecutor:
    pool = _POOLS.get(workers)
    if pool is None:
        warm_up(mappings)
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"))
        atexit.register(pool.shutdown, wait=True, cancel_futures=True)
        _POOLS[workers] = pool
    return pool


def in_pool(function: Callable[[Any], Any], items: Sequence[Any], workers: int = 2) -> list[Any]:
    """Return ``[function(item) for item in items]``, spread over the local pool of ``workers`` processes.

    The pool is the one the cases run in (here when ``workers`` is 1). ``function`` must be a module-level
    function and the items picklable. For work other than cases: a map's figures are drawn by the same
    processes.
    """
    if workers <= 1 or len(items) <= 1:
        return [function(item) for item in items]
    pool = _pool(workers, [])
    return [future.result() for future in [pool.submit(function, item) for item in items]]


def _local(mappings: list[Mapping[str, Any]], workers: int) -> Iterator[Row]:
    if workers <= 1:
        for mapping in mappings:
            yield run_case(mapping)
        return
    futures: list[Future[Row]] = [_pool(workers, mappings).submit(run_case, m) for m in mappings]
    try:
        for future in as_completed(futures):
            yield future.result()
    finally:
        for future in futures:
            future.cancel()


def _dask(mappings: list[Mapping[str, Any]], scheduler: str, timeout: float) -> Iterator[Row]:
    # Imported here, not at the top: a measured start-up cost of 0.61 s CPU (median of 3, 2-core VM at load
    # 2.4) that every local batch, map and tuning run would pay for a cluster it does not use.
    from distributed import Client
    from distributed import as_completed as dask_completed

    try:
        client = Client(scheduler, timeout=f"{timeout}s")  # type: ignore[no-untyped-call]
    except OSError as error:
        raise ValueError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there ({error})") from error
    with client:
        keys = [f"hydro-case-{case_key(m)}" for m in mappings]
        futures = client.map(run_case, mappings, key=keys, pure=False)
        for future in dask_completed(futures):  # type: ignore[no-untyped-call]
            yield future.result()


def run_batch(
    cases: Iterable[Case],
    out: str | Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
    description: str = "cases",
    on_row: Callable[[Row], None] | None = None,
    connect_timeout: float = 30.0,
) -> list[Row]:
    """Run every case not yet in ``out``'s store, in parallel → the rows in case order (duplicates once)."""
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    cases = list(cases)
    store = ResultStore(out)
    keyed = [(case, case.key) for case in cases]
    pending: dict[str, Case] = {}
    for case, key in keyed:
        if key not in store and key not in pending:
            pending[key] = case
    total = len({key for _, key in keyed})
    bar = tqdm(
        total=total,
        initial=total - len(pending),
        desc=description,
        unit="case",
        disable=not progress,
        smoothing=0.1,
        dynamic_ncols=True,
    )
    mappings = [case.mapping for case in pending.values()]
    rows = _dask(mappings, scheduler, connect_timeout) if scheduler else _local(mappings, workers)
    try:
        for row in rows:
            store.put(row)
            if on_row is not None:
                on_row(row)
            bar.update(1)
    finally:
        bar.close()
    table = []
    for case, key in keyed:
        stored = store.get(key)
        assert stored is not None
        table.append({**stored, "overrides": dict(case.overrides)})
    return table


# ----------------------------------------------------------------------------------------------- table
def metric_names(rows: Iterable[Row]) -> list[str]:
    """Return the names of the metrics in ``rows``, each once, in the order they first appear."""
    names: list[str] = []
    for row in rows:
        for name in row.get("metrics", {}):
            if name not in names:
                names.append(name)
    return names


DERIVED = (
    "count_force_n",
    "hunting_band_n",
    "settling_time_band_s",
    "lost_contact_at_s",
    "peak_after_setpoint_n",
)


def flat_rows(rows: Sequence[Row]) -> list[dict[str, Any]]:
    """One flat dict per row: overrides, modifier/k_e/f_r/start, verdict, reason, metrics, derived, key."""
    override_keys: list[str] = []
    for row in rows:
        for key in row.get("overrides", {}):
            if key not in override_keys:
                override_keys.append(key)
    metrics = metric_names(rows)
    flat = []
    for row in rows:
        item: dict[str, Any] = {k: _cell(row.get("overrides", {}).get(k)) for k in override_keys}
        for name in ("modifier", "k_e_n_per_m", "f_r_n", "start", "verdict", "reason"):
            item[name] = row.get(name)
        for name in metrics:
            item[name] = row.get("metrics", {}).get(name)
        for name in DERIVED:
            item[name] = row.get(name)
        item["key"] = row["key"]
        flat.append(item)
    return flat


def _cell(value: Any) -> Any:
    return json.dumps(value) if isinstance(value, dict | list) else value


def write_csv(rows: Sequence[Row], path: str | Path) -> Path:
    """The table: one line per case (:func:`flat_rows`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    flat = flat_rows(rows)
    with path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(flat[0]) if flat else ["key"])
        writer.writeheader()
        for item in flat:
            writer.writerow({k: "" if v is None else v for k, v in item.items()})
    return path


def write_table(rows: Sequence[Row], out: str | Path, stem: str = "results") -> tuple[Path, Path]:
    """``<stem>.csv`` (one row per case) and ``<stem>.json`` (the rows, timing included) in ``out``."""
    folder = Path(out)
    csv_path = write_csv(rows, folder / f"{stem}.csv")
    json_path = folder / f"{stem}.json"
    json_path.write_text(json.dumps(list(rows), indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return csv_path, json_path


def without_timing(rows: Iterable[Row]) -> list[Row]:
    """The deterministic part of rows (for comparing two runs of the same cases)."""
    return [{k: v for k, v in row.items() if k != TIMING} for row in rows]
