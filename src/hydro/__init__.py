"""hydro: force control of hydraulic manipulators within an impedance control framework.

The ROS-free core library, one layer per folder, imports pointing down (docs/architecture.md):
``scenario`` (a scenario file resolved into the wired diagram), the blocks of the thesis's Fig. 4.1 —
``modifiers`` and ``estimation`` (force-reference modifiers and environment estimators, ch. 5),
``impedance`` (the impedance filter, ch. 4.1), ``control`` (joint positioners, ch. 4.2), ``plant`` (the
simulated Unimate MK-II 2000, ch. 3) — then ``loops`` (the blocks closed in process), ``graph`` (the same
as ROS 2 node processes), ``studies`` (the thesis's studies, reports, figures and the commands), and
``base`` under all of them (sample clock, step timing, validation rules).
"""

__version__ = "0.1.0"
