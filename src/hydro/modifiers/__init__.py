"""Force-reference modifiers producing the position reference X_r (thesis ch. 5).

Build one by name with :func:`make_modifier`; every modifier follows :class:`Modifier`'s tick contract.
"""

from hydro.modifiers.base import Modifier
from hydro.modifiers.registry import MODIFIERS, default_parameters, make_modifier

__all__ = ["MODIFIERS", "Modifier", "default_parameters", "make_modifier"]
