"""``diagnostics`` statuses: one status, an array of them stamped with a sample, the levels."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from hydro_bringup.stamp_sync import set_stamp


def diagnostic(
    name: str, level: bytes, message: str, values: Mapping[str, object] | None = None, hardware_id: str = ""
) -> DiagnosticStatus:
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()]
    return status


def diagnostic_array(statuses: Sequence[DiagnosticStatus], t_ns: int) -> DiagnosticArray:
    array = DiagnosticArray()
    set_stamp(array.header, t_ns)
    array.status = list(statuses)
    return array


# DiagnosticStatus levels are `byte` constants (b"\x00" …) in rclpy.
OK, WARN, ERROR, STALE = (
    DiagnosticStatus.OK,
    DiagnosticStatus.WARN,
    DiagnosticStatus.ERROR,
    DiagnosticStatus.STALE,
)
