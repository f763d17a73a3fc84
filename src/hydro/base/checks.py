"""The validation rules of every input hydro reads: one message per rule, naming the key.

A scenario file, a modifier's parameters and a node's parameters are refused the same way: a
``ValueError`` whose text is one line, ``<key> must be <rule>, got <value>``, that the command line
prints as it is (no traceback).
"""

from __future__ import annotations

import copy
import functools
import math
import re
from collections.abc import Mapping, Set
from numbers import Real
from pathlib import Path
from typing import Any

import yaml


def finite(key: str, value: object) -> float:
    """``value`` as a float; refused unless a finite number (booleans are not numbers here)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{key} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{key} must be finite, got {value!r}")
    return number


def positive(key: str, value: object) -> float:
    """A finite number > 0."""
    number = finite(key, value)
    if not number > 0.0:
        raise ValueError(f"{key} must be > 0, got {number}")
    return number


def nonnegative(key: str, value: object) -> float:
    """A finite number >= 0."""
    number = finite(key, value)
    if number < 0.0:
        raise ValueError(f"{key} must be >= 0, got {number}")
    return number


def at_most(key: str, value: float, limit: float, why: str) -> float:
    """``value`` <= ``limit``; ``why`` says what the limit protects."""
    if value > limit:
        raise ValueError(f"{key} must be <= {limit:g} ({why}), got {value:g}")
    return value


#: How many times a benchmark may repeat its timed runs (it reports their median; more says nothing new).
MAX_RUNS = 100


def runs(key: str, value: int) -> int:
    """A number of repetitions: 1 … :data:`MAX_RUNS`."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_RUNS:
        raise ValueError(f"{key} must be a whole number in 1 … {MAX_RUNS}, got {value!r}")
    return value


def count(key: str, value: object) -> int:
    """A non-negative integer."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{key} must be a non-negative integer, got {value!r}")
    return value


def triple(key: str, value: object) -> tuple[float, float, float]:
    """A list of 3 finite numbers."""
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError(f"{key} must be a list of 3 numbers, got {value!r}")
    a, b, c = (finite(f"{key}[{i}]", v) for i, v in enumerate(value))
    return (a, b, c)


def bounds(key: str, value: object, *, positive: bool = False) -> tuple[float, float]:
    """[lower, upper] with lower < upper (and lower > 0 when ``positive``)."""
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ValueError(f"{key} must be [lower, upper], got {value!r}")
    lower = finite(f"{key}[0]", value[0])
    upper = finite(f"{key}[1]", value[1])
    if not lower < upper:
        raise ValueError(f"{key} must have lower < upper, got [{lower}, {upper}] (inverted bounds)")
    if positive and not lower > 0.0:
        raise ValueError(f"{key} lower bound must be > 0, got {lower}")
    return lower, upper


def mapping(key: str, node: object) -> Mapping[str, Any]:
    """A mapping (None reads as an empty one)."""
    if node is None:
        return {}
    if not isinstance(node, Mapping):
        raise ValueError(f"{key} must be a mapping, got {type(node).__name__}")
    return node


def known_keys(node: Mapping[str, Any], allowed: Set[str], prefix: str) -> None:
    """Refuse the first key of ``node`` not in ``allowed``; ``prefix``: the path to ``node`` (``plate.``)."""
    unknown = sorted(str(k) for k in set(node) - set(allowed))
    if unknown:
        raise ValueError(f"{prefix}{unknown[0]} is not a known key (known: {', '.join(sorted(allowed))})")


class _Loader(yaml.CSafeLoader):
    """YAML's safe loader that also reads ``7e4`` and ``1e-3`` as numbers (YAML 1.1 wants a dot)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def yaml_file(path: str | Path, what: str = "file") -> object:
    """Return the parsed contents of the YAML file ``path``.

    Every problem — no such file, a directory, not readable, not UTF-8, not YAML — is one ``ValueError``
    line naming the file (``what``: its kind).
    """
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{file}: no such {what}") from None
    except IsADirectoryError:
        raise ValueError(f"{file}: is a directory, not a {what}") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{file}: not a text (UTF-8) file: {exc.reason} at byte {exc.start}") from None
    except OSError as exc:
        raise ValueError(f"{file}: cannot be read: {exc.strerror}") from None
    try:
        return copy.deepcopy(_parsed(text))
    except yaml.YAMLError as exc:
        raise ValueError(f"{file}: not valid YAML: {_yaml_problem(exc)}") from None


@functools.lru_cache(maxsize=64)
def _parsed(text: str) -> object:
    """Return ``text`` parsed, once per distinct text.

    A batch of runs reads the same parameter files for every case, and parsing them was a third of a 20 s
    case's CPU time (measured, cProfile); callers get a deep copy, so none sees another's changes.
    """
    return yaml.load(text, Loader=_Loader)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """What PyYAML found wrong and where, on one line."""
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        mark = exc.problem_mark
        return f"{exc.problem} (line {mark.line + 1}, column {mark.column + 1})"
    return " ".join(str(exc).split())
