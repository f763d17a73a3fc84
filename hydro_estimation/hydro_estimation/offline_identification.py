"""Off-line environment identification (Lu & Goldenberg, thesis 5.3, eqs 5.16-5.22) as a node.

The ``offline_identification`` modifier node (``hydro_control.modifier``): the two-step procedure (probe
with f_r = 0 at x̂_ei, then load with f_r ≠ 0), then regulation with (5.7) on the estimates, which it
publishes on ``environment_estimate`` (``valid`` once identified).

It starts the procedure at its first sample (``identify_on_start``, as the in-process study does) or on
request: the ``identify_environment`` service (hydro_msgs/srv/IdentifyEnvironment) restarts it from the
next sample with the requested x̂_ei and step-(ii) set-point. Until then it holds the reference in force
with f_ref = 0. The service answers at once (the EventsExecutor runs no coroutine callbacks, and the
procedure takes 2 × ``phase_duration`` of simulated time): ``success`` = accepted, and f1, f2, location,
stiffness of the previous identification (NaN if none); the new result arrives on
``environment_estimate`` with ``valid = true`` and in the log.
"""

from __future__ import annotations

import math

from hydro_bringup.messages import JointSample
from hydro_bringup.parameters import Param
from hydro_bringup.spinning import spin_node
from hydro_control.modifier import Sample
from hydro_msgs.srv import IdentifyEnvironment

from hydro import topics
from hydro.modifiers import make_modifier
from hydro.modifiers.base import Modifier
from hydro.modifiers.offline_identification import OfflineIdentification
from hydro_estimation.estimating import EstimatingModifierNode


class OfflineIdentificationNode(EstimatingModifierNode):
    """The ``offline_identification`` modifier node, with its ``identify_environment`` service."""

    def __init__(self) -> None:
        self._request: tuple[float, float] | None = None
        self._identifying = True
        self._phase = ""
        super().__init__("offline_identification", "offline_identification")
        self._identifying = bool(self.params.values["identify_on_start"])
        if not self._identifying:
            self.modifier = self._holding()
        self.create_service(IdentifyEnvironment, topics.IDENTIFY_ENVIRONMENT, self._on_identify)

    def extra_params(self) -> list[Param]:
        """Add the read-only ``identify_on_start`` parameter."""
        return [
            Param(
                "identify_on_start",
                True,
                "start the two-step procedure at the first sample (false: hold until identify_environment)",
                read_only=True,
            )
        ]

    def restart(self) -> None:
        """Start again for a restarted driver, as the node did at its start.

        The procedure from the first sample (``identify_on_start``) or holding until requested; a pending
        request is dropped.
        """
        self._request, self._phase = None, ""
        self._identifying = bool(self.params.values["identify_on_start"])
        super().restart()
        if not self._identifying:
            self.modifier = self._holding()

    def _holding(self) -> Modifier:
        return make_modifier("none", period=float(self.params.values["control_period"]))

    def _configure(self, values: dict[str, object]) -> None:
        if getattr(self, "_identifying", True):
            super()._configure(values)  # validates; mid-run it restarts the procedure from the last sample
        else:
            self.build(values)  # validate only; the procedure starts on request
            self._a2 = float(values["a2"])  # type: ignore[arg-type]

    def _on_identify(
        self, request: IdentifyEnvironment.Request, response: IdentifyEnvironment.Response
    ) -> IdentifyEnvironment.Response:
        previous = self.modifier.estimate if isinstance(self.modifier, OfflineIdentification) else None
        response.f1 = previous.f_1 if previous else math.nan
        response.f2 = previous.f_2 if previous else math.nan
        response.location = previous.x_e_hat if previous else math.nan
        response.stiffness = previous.k_e_hat if previous else math.nan
        try:
            self.build(
                self.params.values,
                {"x_ei": request.initial_location, "identification_force": request.force_setpoint},
            )
        except ValueError as exc:
            response.success, response.message = False, f"refused: {exc}"
            return response
        self._request = (request.initial_location, request.force_setpoint)
        response.success = True
        response.message = (
            f"identification starts at the next sample (x_ei = {request.initial_location} m, "
            f"f_r = {request.force_setpoint} N); result on {topics.ENVIRONMENT_ESTIMATE}"
        )
        self.get_logger().info(response.message)
        return response

    def set_point(self, t_ns: int, joints: JointSample, f: float, f_r: float) -> float:
        """Start a requested identification, log phase changes and return f_r (0 while holding)."""
        if self._request is not None:
            x_ei, force = self._request
            self._request = None
            modifier = self.build(self.params.values, {"x_ei": x_ei, "identification_force": force})
            self.install(modifier, Sample(joints, f, f_r, self.in_force()))
            self._identifying = True
        current = self.modifier
        if isinstance(current, OfflineIdentification) and current.phase != self._phase:
            self._phase = current.phase
            estimate = current.estimate
            detail = (
                f": x_e_hat = {estimate.x_e_hat:.5f} m, k_e_hat = {estimate.k_e_hat:.1f} N/m "
                f"(f1 = {estimate.f_1:.2f} N, f2 = {estimate.f_2:.2f} N)"
                if estimate
                else (f": {current.failure}" if current.failure else "")
            )
            self.get_logger().info(f"t = {t_ns / 1e9:.3f} s: phase {self._phase}{detail}")
        return f_r if self._identifying else 0.0


def main(args: list[str] | None = None) -> None:
    """Run the off-line identification modifier node until shutdown."""
    spin_node(OfflineIdentificationNode, args)


if __name__ == "__main__":
    main()
