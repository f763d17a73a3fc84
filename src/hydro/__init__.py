"""hydro: force control of hydraulic manipulators within an impedance control framework.

The ROS-free core library. Sub-packages follow the thesis's block diagram (Fig. 4.1):
``plant`` (the simulated Unimate MK-II 2000, ch. 3), ``control`` (joint positioners, ch. 4.2),
``impedance`` (the impedance filter, ch. 4.1), ``modifiers`` and ``estimation`` (force-reference
modifiers and environment estimators, ch. 5) and ``scenario`` (the in-process runner).
"""

__version__ = "0.1.0"
