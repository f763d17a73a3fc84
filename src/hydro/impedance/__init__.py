"""Position-based impedance control (thesis ch. 4.1, 4.3): target impedance, filter, joint set-points."""

from hydro.impedance.filter import ImpedanceFilter
from hydro.impedance.target import FORMS, TargetImpedance
from hydro.impedance.targets import regulation_form, study_target

__all__ = ["FORMS", "ImpedanceFilter", "TargetImpedance", "regulation_form", "study_target"]
