"""The driver's safety layer and the controllers' side of it, one concern a module.

- :mod:`hydro.safety.limits`: the driver's limits and the value bounds every input is checked by at start,
  from the arm's parameter file;
- :mod:`hydro.safety.valves`: what reaches the valves (:class:`hydro.safety.valves.Safety`), who may
  command them, the e-stop per source;
- :mod:`hydro.safety.hold`: what a controller block does while a stop holds
  (:class:`hydro.safety.hold.Freeze`, :class:`hydro.safety.hold.HoldClock`).

The controllers' gain bounds are :mod:`hydro.control.gains`.
"""
