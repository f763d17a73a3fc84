"""Where the repository's files outside the package are: the one place the core finds ``scenarios/``.

The core runs from the repository (an editable install, ``scripts/setup``): this file is
``src/hydro/base/paths.py``, three folders below the top. Everything that opens a file by its place in the
repository (a scenario file: :data:`SCENARIOS`; the conformance checks in ``tests/ros``:
:data:`REPOSITORY`) imports it from here.
"""

from __future__ import annotations

from pathlib import Path

#: The top of the repository.
REPOSITORY = Path(__file__).resolve().parents[3]
#: The scenario files (format: scenarios/README.md); the thesis benchmark is ``benchmark.yaml``.
SCENARIOS = REPOSITORY / "scenarios"

__all__ = ["REPOSITORY", "SCENARIOS"]
