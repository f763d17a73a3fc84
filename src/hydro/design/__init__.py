"""Design tools built on the in-process closed loop: batches, robustness maps and gain tuning.

Batches of scenarios (:mod:`~hydro.design.batch`), robustness maps over environment stiffness × set-point ×
start (:mod:`~hydro.design.map`), and gain tuning against a worst case over a stiffness range
(:mod:`~hydro.design.tune`). Verdicts from the physics are in :mod:`~hydro.design.verdict`; the scenario API
comes in through :mod:`hydro.design.scenario_api` only.
"""
