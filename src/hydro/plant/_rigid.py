"""The rigid-body functions the plant uses (branch ``rigid``; a stand-in until it is merged)."""

from __future__ import annotations

from hydro.plant._rigid_stub import (
    LINK_FIELDS,
    forward_kinematics,
    gravity_terms,
    jacobian,
    mass_matrix,
    velocity_terms,
)

__all__ = ["LINK_FIELDS", "forward_kinematics", "gravity_terms", "jacobian", "mass_matrix", "velocity_terms"]
