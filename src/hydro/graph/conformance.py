"""``hydro conformance --driver "COMMAND LINE" [--lockstep] [--json]``: the driver conformance checks.

They run against any command that starts a driver (an installed executable, a script, a container wrapper).

The checks are the conformance tests of this repository (``tests/ros/test_driver_conformance.py``,
``test_driver_force_limit.py``, ``test_driver_heartbeat.py``, and ``test_driver_lockstep.py`` with
``--lockstep``), which check only what
docs/driver.md's topic contract says; they run in a pytest process of their own against ``COMMAND LINE``
(``HYDRO_DRIVER_COMMAND``), in the caller's ``ROS_DOMAIN_ID`` when it is set. Each check is one entry:
passed, skipped or failed, the measured figures it recorded, and the reason of a failure (the first line
of the assertion).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from hydro.base.paths import REPOSITORY

#: The repository's ROS tests (the checks live there; a source tree is needed to run them).
ROS_TESTS = REPOSITORY / "tests" / "ros"
MODULES = ("test_driver_conformance.py", "test_driver_force_limit.py", "test_driver_heartbeat.py")
LOCKSTEP_MODULES = ("test_driver_lockstep.py",)


@dataclass(frozen=True)
class Check:
    """One conformance check's result: its name, outcome, the figures it recorded and a failure's reason."""

    name: str
    outcome: str  #: passed | failed | skipped
    figures: dict[str, str] = field(default_factory=dict)
    message: str = ""

    @property
    def passed(self) -> bool:
        """Whether the check passed."""
        return self.outcome == "passed"

    def as_dict(self) -> dict[str, object]:
        """Return the check as one flat JSON entry: name, outcome, figures and any message."""
        return {"check": self.name, "passed": self.passed, "outcome": self.outcome, **self.figures,
                **({"message": self.message} if self.message else {})}  # fmt: skip


def run_conformance(command: str, lockstep: bool = False, timeout: float = 1800.0) -> list[Check]:
    """Run the checks against the driver ``command`` starts; one :class:`Check` per check."""
    if not command.strip():
        raise ValueError("--driver must be a command line that starts the driver")
    modules = [ROS_TESTS / m for m in (*MODULES, *(LOCKSTEP_MODULES if lockstep else ()))]
    missing = [str(m) for m in modules if not m.is_file()]
    if missing:
        raise ValueError(
            f"the conformance checks are not here ({', '.join(missing)}): run from a source tree"
        )
    env = {**os.environ, "HYDRO_DRIVER_COMMAND": command, "HYDRO_DRIVER_LOCKSTEP": "1" if lockstep else "0"}
    with tempfile.TemporaryDirectory(prefix="hydro-conformance-") as tmp:
        report = Path(tmp) / "report.xml"
        argv = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={report}",
                "-o", "junit_family=xunit1", *map(str, modules)]  # fmt: skip
        subprocess.run(argv, env=env, cwd=REPOSITORY, timeout=timeout, check=False,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        if not report.is_file():
            raise RuntimeError("the conformance checks wrote no report")
        return checks_from_junit(report.read_text())


def checks_from_junit(xml: str) -> list[Check]:
    """The checks of a pytest JUnit XML report (``record_property`` figures included)."""
    out = []
    for case in ET.fromstring(xml).iter("testcase"):
        name = case.get("name", "?").removeprefix("test_")
        figures = {p.get("name", ""): p.get("value", "") for p in case.iter("property")}
        outcome, message = "passed", ""
        for tag in ("failure", "error"):
            node = case.find(tag)
            if node is not None:
                outcome, message = "failed", (node.get("message") or "").splitlines()[0][:300]
        skipped = case.find("skipped")
        if skipped is not None:
            outcome, message = "skipped", (skipped.get("message") or "")[:300]
        out.append(Check(name, outcome, figures, message))
    return out
