"""The estimating modifier nodes' common part: the environment estimate published with every reference.

``EstimatingModifierNode`` is a ``hydro_control.modifier.ModifierNode`` (the modifier between the task and the
filter, its parameters, holds, restarts and take-over) that also publishes ``environment_estimate`` —
(x̂_e, k̂_e) of the modifier in force, ``valid`` once it has estimates — stamped t_k, built right after
the ``position_reference`` of t_k went out. The estimators of thesis 5.3 and 5.4 (off-line identification,
indirect adaptive) are these nodes; their mathematics is the core's (``hydro.modifiers``).
"""

from __future__ import annotations

from functools import partial
from typing import Any

from hydro_bringup.messages import estimate_layout, estimate_msg
from hydro_bringup.qos import CHAIN_QOS
from hydro_control.modifier import ModifierNode, Sample
from hydro_msgs.msg import EnvironmentEstimate

from hydro import topics
from hydro.modifiers.base import Modifier


class EstimatingModifierNode(ModifierNode):
    """A modifier node that publishes its modifier's environment estimate with every reference."""

    def create_extra_publishers(self) -> None:
        """Create the ``environment_estimate`` publisher, right after the reference's."""
        self._pub_estimate = self.create_publisher(
            EnvironmentEstimate, topics.ENVIRONMENT_ESTIMATE, CHAIN_QOS
        )

    def install(self, modifier: Modifier, sample: Sample | None = None) -> None:
        """Run ``modifier`` from now on, its estimate's message layout built now, not on the first sample."""
        estimate_layout(modifier.name)
        super().install(modifier, sample)

    def extra_outputs(self, t_ns: int) -> list[tuple[Any, Any]]:
        """Return the estimate of t_k, built after the reference went out."""
        assert self.modifier is not None
        return [(self._pub_estimate, partial(estimate_of, t_ns, self.modifier))]


def estimate_of(t_ns: int, modifier: Modifier) -> bytes:
    """Return the ``environment_estimate`` message of ``modifier`` at t_k (not valid if it has none)."""
    estimates = modifier.estimates()
    if not estimates:
        return estimate_msg(t_ns, modifier.name, 0.0, 0.0, False)
    return estimate_msg(t_ns, modifier.name, estimates["x_e_hat"], estimates["k_e_hat"], True)
