"""Environment estimation: off-line identification (thesis 5.3) and on-line estimation (5.4)."""

from hydro.estimation.offline_identification import (
    EnvironmentEstimate,
    identify_environment,
    steady_state_force,
)
from hydro.estimation.online_estimation import predicted_force, seraji_colbaugh_update

__all__ = [
    "EnvironmentEstimate",
    "identify_environment",
    "predicted_force",
    "seraji_colbaugh_update",
    "steady_state_force",
]
