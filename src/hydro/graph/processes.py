"""Start ROS 2 executables the way ``ros2 run PKG EXE --ros-args …`` would, and stop every one of them.

The executable is looked up in the ament index (``<prefix>/lib/<pkg>/<exe>`` for the first prefix in
``AMENT_PREFIX_PATH`` that registers the package), parameters go in through a ``--params-file`` and remaps
as ``-r from:=to``. Each process runs in its own session, so a terminal's Ctrl-C reaches only the
supervisor, which then stops the graph in order: SIGINT, then SIGTERM, then SIGKILL; nothing outlives it.
A supervisor that is killed itself cannot do that: each node is told its supervisor's pid
(:data:`hydro.base.supervisor.SUPERVISOR_ENV`) and stops on its own, handing over what it published,
once it is no longer that process's child (hydro_bringup.spinning.spin_nodes).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import yaml

from hydro.base.supervisor import SUPERVISOR_ENV


class NotInstalledError(LookupError):
    """A package or executable is not where ``ros2 run`` would look."""


def package_prefix(package: str) -> Path:
    """The install prefix that registers ``package`` in the ament index (what ``ros2 run`` searches)."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix and (Path(prefix) / "share/ament_index/resource_index/packages" / package).is_file():
            return Path(prefix)
    raise NotInstalledError(
        f"package {package!r} is not in the ament index (AMENT_PREFIX_PATH); build and source the workspace"
    )


#: Environment variable naming the Fast DDS XML profile every process of the graph loads.
DDS_PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def dds_profile() -> Path | None:
    """Return the path of hydro's Fast DDS participant profile, or None if not installed.

    The profile is ``hydro_bringup/config/fastdds.xml``: a dead process is dropped from the graph 2 s after
    it stops announcing itself, not 20 s.
    """
    try:
        path = package_prefix("hydro_bringup") / "share/hydro_bringup/config/fastdds.xml"
    except NotInstalledError:
        return None
    return path if path.is_file() else None


def dds_environment(env: Mapping[str, str]) -> dict[str, str]:
    """``env`` with :data:`DDS_PROFILE_VARIABLE` set to :func:`dds_profile` unless the caller chose one."""
    out = dict(env)
    if not out.get(DDS_PROFILE_VARIABLE):
        profile = dds_profile()
        if profile is not None:
            out[DDS_PROFILE_VARIABLE] = str(profile)
    return out


def executable_path(package: str, executable: str) -> Path:
    """Return the installed ``executable`` of ``package``; NotInstalledError if it is not there."""
    path = package_prefix(package) / "lib" / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise NotInstalledError(f"no executable {executable!r} in package {package!r} (looked at {path})")
    return path


@dataclass(frozen=True)
class NodeSpec:
    """One node process: ``ros2 run package executable --ros-args -r __node:=name -p … -r …``."""

    package: str
    executable: str
    name: str
    parameters: Mapping[str, Any] = field(default_factory=dict)
    remaps: Mapping[str, str] = field(default_factory=dict)
    use_sim_time: bool = False
    #: ROS namespace of the node ('' = the root); its relative topics and ``clock`` resolve inside it
    namespace: str = ""

    def ros_args(self, params_file: Path | None) -> list[str]:
        """What follows the executable: ``--ros-args -r __node:=… [-r __ns:=…] [--params-file …] -r …``."""
        args = ["--ros-args", "-r", f"__node:={self.name}"]
        if self.namespace:
            args += ["-r", f"__ns:={self.namespace}"]
        if params_file is not None:
            args += ["--params-file", str(params_file)]
        for source, target in self.remaps.items():
            args += ["-r", f"{source}:={target}"]
        return args

    def parameter_file(self) -> dict[str, Any]:
        """Return the node's ``--params-file``, keyed ``/**`` so that it applies under any name and namespace.

        One file per node: a key by bare node name matches only a node in the root namespace.
        """
        parameters = dict(self.parameters)
        if self.use_sim_time:
            parameters["use_sim_time"] = True
        return {"/**": {"ros__parameters": _plain(parameters)}}

    def argv(self, params_dir: Path) -> list[str]:
        """Return the node's command line, writing its parameter file into ``params_dir`` if it has one."""
        path = None
        if self.parameters or self.use_sim_time:
            path = params_dir / f"{self.name}.yaml"
            path.write_text(yaml.safe_dump(self.parameter_file()))
        return [str(executable_path(self.package, self.executable)), *self.ros_args(path)]


@dataclass(frozen=True)
class ComposedSpec:
    """Several nodes in one process (``hydro_bringup composed``), each keeping its name and parameters."""

    name: str
    members: tuple[NodeSpec, ...]

    def argv(self, params_dir: Path) -> list[str]:
        """Return the process's command line, writing the members' parameter file into ``params_dir``."""
        argv = [str(executable_path("hydro_bringup", "composed"))]
        argv += [f"{m.package}/{m.executable}" for m in self.members]
        argv += ["--ros-args"]
        sections = {}
        for m in self.members:
            parameters = dict(m.parameters)
            if m.use_sim_time:
                parameters["use_sim_time"] = True
            sections[f"/**/{m.name}"] = {"ros__parameters": _plain(parameters)}  # in any namespace
        path = params_dir / f"{self.name}.yaml"
        path.write_text(yaml.safe_dump(sections))
        argv += ["--params-file", str(path)]
        for m in self.members:
            for source, target in m.remaps.items():
                argv += ["-r", f"{m.name}:{source}:={target}"]  # a remap for that node only
        return argv


def composed(
    nodes: Sequence[NodeSpec], name: str, keep_apart: Sequence[str]
) -> list[NodeSpec | ComposedSpec]:
    """``nodes`` with every node not named in ``keep_apart`` moved into one process called ``name``."""
    apart = [n for n in nodes if n.name in keep_apart]
    together = tuple(n for n in nodes if n.name not in keep_apart)
    return [*apart, ComposedSpec(name, together)] if together else list(apart)


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "item"):  # numpy scalar
        return value.item()
    return value


class Graph:
    """A set of node processes started together and always stopped together (a context manager)."""

    def __init__(
        self,
        nodes: Sequence[NodeSpec | ComposedSpec],
        log_dir: Path,
        env: Mapping[str, str] | None = None,
        stop_last: Sequence[str] = (),
    ) -> None:
        self.nodes: list[NodeSpec | ComposedSpec] = list(nodes)
        self.stop_last = tuple(stop_last)  #: nodes stopped after the others (see :meth:`stop`)
        self.log_dir = log_dir
        self.env = dds_environment({**os.environ, **(env or {})})
        self.processes: dict[str, subprocess.Popen[bytes]] = {}
        self._logs: list[IO[bytes]] = []
        #: the parameter files the nodes are started with (``--params-file``), kept with their logs
        self._params_dir = log_dir / "params"

    def __enter__(self) -> Graph:
        self.start()
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self.stop()

    def start(self) -> None:
        """Start every node in a session of its own, logging to ``<log_dir>/<name>.log``."""
        self._params_dir.mkdir(parents=True, exist_ok=True)
        for spec in self.nodes:
            if spec.name in self.processes:
                raise ValueError(f"two nodes named {spec.name!r}")
            log = open(self.log_dir / f"{spec.name}.log", "wb")  # noqa: SIM115 (closed in stop())
            self._logs.append(log)
            self.processes[spec.name] = subprocess.Popen(
                spec.argv(self._params_dir), stdout=log, stderr=subprocess.STDOUT, env=self._node_env(),
                start_new_session=True,
            )  # fmt: skip

    def start_node(self, spec: NodeSpec | ComposedSpec) -> subprocess.Popen[bytes]:
        """Add one more node to a running graph (e.g. a swapped-in modifier)."""
        self.nodes.append(spec)
        log = open(self.log_dir / f"{spec.name}.log", "ab")  # noqa: SIM115
        self._logs.append(log)
        proc = subprocess.Popen(
            spec.argv(self._params_dir), stdout=log, stderr=subprocess.STDOUT, env=self._node_env(),
            start_new_session=True,
        )  # fmt: skip
        self.processes[spec.name] = proc
        return proc

    def _node_env(self) -> dict[str, str]:
        """The nodes' environment: the graph's, and this process as their supervisor."""
        return {**self.env, SUPERVISOR_ENV: str(os.getpid())}

    def failed(self) -> dict[str, int]:
        """Nodes that have exited, with their exit codes."""
        return {name: p.returncode for name, p in self.processes.items() if p.poll() is not None}

    def stop_node(self, name: str, timeout: float = 15.0) -> int:
        """SIGINT node ``name``; SIGTERM after ``timeout`` [s], SIGKILL after another.

        A stopping node hands over what it published for at most ``FLUSH_TIMEOUT_S`` = 10 s
        (hydro_bringup.spinning), so the default leaves it that and more.
        """
        return _stop(self.processes[name], timeout)

    def stop(
        self, timeout: float = 15.0, last: Sequence[str] | None = None, last_timeout: float = 60.0
    ) -> dict[str, int]:
        """SIGINT every node, wait, escalate; returns the exit codes.

        The nodes named in ``last`` (default: :attr:`stop_last`; the recorder) are stopped only after the
        others have ended, and are given ``last_timeout`` [s]: a recorder hears the graph to its end and must
        not be killed while it finishes its bag (a loaded machine can make that slow).
        """
        last = self.stop_last if last is None else tuple(last)
        codes = {}
        for group, wait in (
            ([n for n in self.processes if n not in last], timeout),
            (list(last), last_timeout),
        ):
            procs = {name: self.processes[name] for name in group if name in self.processes}
            for proc in procs.values():
                if proc.poll() is None:
                    _signal(proc, signal.SIGINT)
            deadline = time.monotonic() + wait
            for name, proc in procs.items():
                codes[name] = _stop(proc, max(0.1, deadline - time.monotonic()), interrupt=False)
        for log in self._logs:
            log.close()
        self._logs.clear()
        return codes

    def log_text(self, name: str) -> str:
        """Return the log of node ``name`` so far ("" if it has none)."""
        path = self.log_dir / f"{name}.log"
        return path.read_text(errors="replace") if path.exists() else ""


def _signal(proc: subprocess.Popen[bytes], sig: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, sig)


def _stop(proc: subprocess.Popen[bytes], timeout: float, interrupt: bool = True) -> int:
    """Wait for ``proc`` to end after one SIGINT (unless already sent), escalating to SIGTERM, SIGKILL.

    Never a second SIGINT: a node shutting down (the recorder finishing its bag) must not be interrupted.
    """
    if interrupt and proc.poll() is None:
        _signal(proc, signal.SIGINT)
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            return proc.wait(timeout)
        except subprocess.TimeoutExpired:
            _signal(proc, sig)
    return proc.wait()
