"""Tests of hydro_bringup's ROS-free modules: they run without a built workspace too (the package from its
source folder when ``install/`` is not sourced; the repository's ``hydro_bringup/`` folder alone would be
taken for a namespace package)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

_SPEC = importlib.util.find_spec("hydro_bringup")
if _SPEC is None or _SPEC.origin is None:
    sys.path.append(str(Path(__file__).resolve().parents[2] / "hydro_bringup"))
