"""``diagnostics`` statuses: one status, an array of them stamped with a sample, the levels."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from hydro_bringup.stamp_sync import set_stamp

#: The recorder's status naming, per topic it expects (the driver's), the stamp of the first message it
#: recorded [ns]: the driver watch counts an external driver's run from the first sample both have heard,
#: so the bag holds the run from its start (discovery between the recorder and a newly started driver can
#: finish after the watch's: the recorder then missed the first samples of the run, 40 of 3734 once).
RECORDER_FIRST_SAMPLES = "recorder: first samples"


#: The ``hardware_id`` prefix of a hydro node's statuses that name no hardware of their own.
SOFTWARE_ID = "hydro"


def diagnostic(
    name: str, level: bytes, message: str, values: Mapping[str, object] | None = None, hardware_id: str = ""
) -> DiagnosticStatus:
    """Return one ``diagnostics`` status, its ``values`` as key-value strings.

    ``hardware_id`` defaults to ``hydro/<node>``, the node being the part of ``name`` before its first
    colon (``npi_controller: inputs`` → ``hydro/npi_controller``): an aggregator groups statuses by it, and
    an empty one is refused by some (issue 24 item 5).
    """
    if not hardware_id:
        hardware_id = f"{SOFTWARE_ID}/{name.split(':', 1)[0].strip()}"
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()]
    return status


def diagnostic_array(statuses: Sequence[DiagnosticStatus], t_ns: int) -> DiagnosticArray:
    """Return the ``statuses`` as one diagnostic array stamped with sample ``t_ns``."""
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
