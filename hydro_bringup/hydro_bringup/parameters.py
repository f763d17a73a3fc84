"""ROS parameters validated like the core validates its blocks.

Declared with description and range, checked at start and on every change through the core's
``ValueError``; a refused change keeps the old configuration.

Nodes stay thin: they declare their parameters as :class:`Param` specs and hand a ``configure`` callable
that builds the core block from the values (raising ``ValueError`` with the reason on a bad value). The same
callable validates at start and on every change.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from hydro.control.gains import check_retune


@dataclass(frozen=True)
class Param:
    """A ROS parameter with its description and (optional) range, as ``ros2 param describe`` shows it.

    ``retune``: while running, a change must stay within ``hydro.control.gains.RETUNE_FACTOR`` of the value
    the node started with (controller gains: nobody on the domain loosens them to absurd values).
    """

    name: str
    default: Any
    description: str
    range: tuple[float, float] | None = None
    read_only: bool = False
    retune: bool = False

    def descriptor(self) -> ParameterDescriptor:
        """Return the parameter's ROS descriptor: description, read-only flag and range (TypeError if bad)."""
        d = ParameterDescriptor(name=self.name, description=self.description, read_only=self.read_only)
        if self.range is not None:
            lo, hi = self.range
            if isinstance(self.default, bool) or not isinstance(self.default, int | float):
                raise TypeError(f"range given for non-numeric parameter {self.name}")
            if isinstance(self.default, int):
                d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
            else:
                d.floating_point_range = [
                    FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)
                ]
        return d


class Parameters:
    """Declares ``specs`` on ``node``; ``configure(values)`` validates and applies, at start and on change."""

    def __init__(
        self, node: Node, specs: Sequence[Param], configure: Callable[[dict[str, Any]], None]
    ) -> None:
        self._node = node
        self._configure = configure
        for spec in specs:
            declare(node, spec.name, spec.default, spec.descriptor())
        self.values: dict[str, Any] = {s.name: node.get_parameter(s.name).value for s in specs}
        #: the values the node started with, of the parameters retuned only within a factor of them
        self.start: dict[str, Any] = {s.name: self.values[s.name] for s in specs if s.retune}
        configure(
            dict(self.values)
        )  # a bad start-up value raises: the node refuses to start, with the reason
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        candidate = dict(self.values)
        candidate.update({p.name: p.value for p in params if p.name in candidate})
        try:
            for name, start in self.start.items():
                if candidate[name] != self.values[name]:
                    starts, values = _floats(start), _floats(candidate[name])
                    if len(starts) != len(values):
                        raise ValueError(f"{name} must keep {len(starts)} entries, got {len(values)}")
                    for i, (a, b) in enumerate(zip(starts, values, strict=True)):
                        check_retune(name if len(starts) == 1 else f"{name}[{i}]", a, b)
            self._configure(candidate)
        except (ValueError, TypeError) as exc:
            self._node.get_logger().warning(f"refused parameter change: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.values = candidate
        return SetParametersResult(successful=True)


def _floats(value: Any) -> list[float]:
    """A parameter value as a list of floats (a double array comes as a list or an ``array.array``)."""
    if isinstance(value, str | bytes):
        raise ValueError(f"expected numbers, got {value!r}")
    return [float(v) for v in value] if hasattr(value, "__len__") else [float(value)]


_TYPE_NAMES = {
    bool: "a boolean", int: "an integer", float: "a floating-point number",
    str: "a string",
}  # fmt: skip


def declare(node: Node, name: str, default: Any, descriptor: ParameterDescriptor) -> Any:
    """Declare a parameter of ``node``, refusing a bad start value with a one-line ``ValueError``.

    ``node.declare_parameter`` with a one-line ``ValueError`` naming the parameter and the rule when the
    value given at start (``--ros-args -p``, a parameter file) is out of range or of the wrong type.
    """
    try:
        return node.declare_parameter(name, default, descriptor).value
    except InvalidParameterValueException:
        rule = "is invalid"
        if descriptor.floating_point_range:
            r = descriptor.floating_point_range[0]
            rule = f"must be within [{r.from_value:g}, {r.to_value:g}]"
        elif descriptor.integer_range:
            i = descriptor.integer_range[0]
            rule = f"must be an integer within [{i.from_value}, {i.to_value}]"
        raise ValueError(f"{name} {rule}{_given(node, name)}") from None
    except InvalidParameterTypeException:
        kind = type(default[0]) if isinstance(default, list) and default else type(default)
        wanted = _TYPE_NAMES.get(kind, kind.__name__)
        if isinstance(default, list):
            wanted = f"a list of {wanted.split(' ', 1)[1]}s"
        given = _given(node, name)
        override = getattr(node, "_parameter_overrides", {}).get(name)
        if kind is float and override is not None and isinstance(override.value, int | list):
            given += " (an integer: write it with a decimal point, e.g. 5.0)"
        raise ValueError(f"{name} must be {wanted}{given}") from None


def _given(node: Node, name: str) -> str:
    """', got VALUE' for the start-up value given for ``name`` (a ``--ros-args`` override), if known."""
    override = getattr(node, "_parameter_overrides", {}).get(name)  # rclpy keeps them on the node
    return "" if override is None else f", got {override.value!r}"
