"""On-line indirect adaptive force control (Seraji & Colbaugh, thesis 5.4, eq. 5.36) as a node.

The ``indirect_adaptive`` modifier node (``hydro_control.modifier``) that also publishes its estimate
(x̂_e, k̂_e) on ``environment_estimate`` with every ``position_reference``, both stamped t_k.
"""

from __future__ import annotations

from hydro_bringup.spinning import spin_node

from hydro_estimation.estimating import EstimatingModifierNode


class IndirectAdaptiveNode(EstimatingModifierNode):
    """The ``indirect_adaptive`` modifier node, publishing its estimate on ``environment_estimate``."""

    def __init__(self) -> None:
        super().__init__("indirect_adaptive", "indirect_adaptive")


def main(args: list[str] | None = None) -> None:
    """Run the indirect adaptive modifier node until shutdown."""
    spin_node(IndirectAdaptiveNode, args)


if __name__ == "__main__":
    main()
