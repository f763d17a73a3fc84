"""The controllers' hold while a stop holds (hydro.safety.hold), without ROS."""

from __future__ import annotations

import numpy as np

from hydro.base.clock import CONTROL_PERIOD
from hydro.safety.hold import Freeze, HoldClock

T = CONTROL_PERIOD


def test_a_frozen_block_answers_with_the_output_in_force_and_steps_on_after_the_hold() -> None:
    from hydro.safety.valves import SafetyStatus

    freeze: Freeze[int] = Freeze()
    calls = []

    def step() -> int:
        calls.append(1)
        return len(calls)

    assert freeze(step) == 1
    assert freeze.update(SafetyStatus(hold=True, cause="estop", valves_closed=True, latched=True))
    assert [freeze(step) for _ in range(3)] == [1, 1, 1] and len(calls) == 1 and freeze.held == 3
    assert freeze.update(SafetyStatus(hold=False, cause="", valves_closed=False))
    assert freeze(step) == 2  # the state stepped once more: from where the hold found it


def test_a_block_holds_while_the_valves_stay_closed_before_any_command_after_the_margin() -> None:
    """Realtime: the driver's samples run on while no command is applied; a block steps for the first
    CLOSED_HOLD_AFTER_SAMPLES periods after the state's stamp (in lockstep no later sample exists before
    the first command), then holds until the valves open; a hold holds from its first sample."""
    from hydro.safety.hold import CLOSED_HOLD_AFTER_SAMPLES
    from hydro.safety.valves import SafetyStatus

    period = 2_000_000
    freeze: Freeze[int] = Freeze(period)
    calls = []

    def step() -> int:
        calls.append(1)
        return len(calls)

    t0 = 7 * period  # a realtime driver's clock: not from 0
    freeze.update(SafetyStatus(), t0)  # the driver's first state: no command yet, valves closed, no hold
    assert freeze.unpowered and not freeze.holding
    margin = CLOSED_HOLD_AFTER_SAMPLES
    outputs = [freeze(step, t0 + k * period) for k in range(margin + 4)]
    assert outputs == [*range(1, margin + 2), *[margin + 1] * 3]  # stepped through the margin, then held
    assert freeze.held == 3
    # the first command applied: the valves open, the block steps on from the value in force
    freeze.update(SafetyStatus(valves_closed=False, cause="", reason=""), t0 + (margin + 3) * period)
    assert not freeze.unpowered and freeze(step, t0 + (margin + 4) * period) == margin + 2
    # without a period (the in-process loops) closed valves alone never hold
    plain: Freeze[int] = Freeze()
    plain.update(SafetyStatus(), 0)
    assert [plain(step, k * period) for k in range(20)] == list(range(margin + 3, margin + 23))
    # a block that has no output yet steps once even when it starts late
    late: Freeze[int] = Freeze(period)
    late.update(SafetyStatus(), 0)
    assert late(lambda: 41, 1000 * period) == 41 and late(lambda: 42, 1001 * period) == 41


def test_a_state_is_in_force_from_the_sample_after_its_stamp() -> None:
    """A state stamped t_k governs samples after t_k; a block behind the driver that answers t_k or older
    after hearing it answers them under the state before (a realtime modifier stepped sample t_k - T on
    hearing the 'valves apply commands' state stamped t_k: two samples ahead of the arm)."""
    from hydro.safety.hold import CLOSED_HOLD_AFTER_SAMPLES
    from hydro.safety.valves import SafetyStatus

    period = 5_000_000
    freeze: Freeze[int] = Freeze(period)
    running = SafetyStatus(valves_closed=False, cause="", reason="running")
    freeze.update(running, 0)
    freeze.update(SafetyStatus(valves_closed=True, hold=True, cause="estop", reason="e-stop"), 10 * period)
    assert freeze.holding  # the newest state
    assert [freeze.holds_at(k * period) for k in (9, 10, 11)] == [False, False, True]
    freeze.update(running, 20 * period)
    assert [freeze.holds_at(k * period) for k in (19, 20, 21)] == [True, True, False]
    # unpowered valves: held from the margin's end through the stamp of the state that opens them
    start: Freeze[int] = Freeze(period)
    start.update(SafetyStatus(), 0)
    opened = 40 * period
    start.update(running, opened)
    late = CLOSED_HOLD_AFTER_SAMPLES + 1
    assert [start.holds_at(k * period) for k in (late - 1, late, 40, 41)] == [False, True, True, False]


def test_the_joint_controllers_answer_unpowered_samples_with_a_trial_step_that_integrates_nothing() -> None:
    """Freeze.held_unpowered marks the samples held for unpowered valves, not a stop's; a trial step
    (JointControllers.trial) gives a step's voltages and leaves the integrals as they were, however many."""
    from hydro.control.controller import JointControllers
    from hydro.control.gains import load_gains
    from hydro.safety.hold import CLOSED_HOLD_AFTER_SAMPLES
    from hydro.safety.valves import SafetyStatus

    period = 5_000_000
    freeze: Freeze[int] = Freeze(period)
    freeze.update(SafetyStatus(), 0)
    after = (CLOSED_HOLD_AFTER_SAMPLES + 1) * period
    assert not freeze.held_unpowered(CLOSED_HOLD_AFTER_SAMPLES * period) and freeze.held_unpowered(after)
    freeze.update(SafetyStatus(valves_closed=True, hold=True, cause="estop", reason="e-stop"), after)
    assert freeze.holds_at(after + period) and not freeze.held_unpowered(after + period)

    gains = [load_gains(s) for s in ("simulation", "simulation", "extension")]
    controllers = JointControllers(["npi"] * 3, 0.005, gains, resolution=np.array([1e-4, 1e-4, 1e-5]))
    q, q_d, zero = np.array([0.1, 0.5, 0.3]), np.array([0.1, 0.501, 0.3002]), np.zeros(3)
    before = controllers.state.copy()
    tried = []
    for k in range(50):  # one trial per sample, as the NPI node answers them
        with controllers.trial():
            tried.append(controllers.step(k * 0.005, q, q_d, zero, zero))
    assert np.array_equal(controllers.state, before)
    assert np.array_equal(tried[0], tried[-1])  # nothing integrated between the trials
    with controllers.trial():  # steps inside integrate as usual
        first, second = (controllers.step(k * 0.005, q, q_d, zero, zero) for k in range(2))
        assert not np.array_equal(first, second)
    stepped = controllers.step(0.0, q, q_d, zero, zero)
    assert np.array_equal(stepped, tried[0]) and not np.array_equal(controllers.state, before)


def test_steps_before_the_first_state_are_undone_when_it_says_no_command_was_applied() -> None:
    """A late node can hear samples before the driver's transient-local state: it takes "no command
    applied" as in force from the first sample it answers, so it steps the margin's samples and then
    holds; its steps for samples the first state (no command applied yet) holds are undone, state and
    output; steps the state does not hold (lockstep's t_0 within the margin), or any before a state that
    says commands apply, stay."""
    from hydro.safety.hold import CLOSED_HOLD_AFTER_SAMPLES
    from hydro.safety.valves import SafetyStatus

    period = 5_000_000
    margin = CLOSED_HOLD_AFTER_SAMPLES

    def block() -> tuple[Freeze[int], list[int]]:
        integral = [0]

        def restore(kept: int) -> None:
            integral[0] = kept

        return Freeze(period, keep=(lambda: integral[0], restore)), integral

    def step(integral: list[int]) -> int:
        integral[0] += 1
        return integral[0]

    late, integral = block()  # the driver's clock ran from 0; this node's first samples are at 1 s on
    for k in range(200, 209):
        late(lambda: step(integral), k * period)
    assert integral == [margin + 1]  # the first sample and the margin's stepped, the rest held
    assert late.held_unpowered(209 * period) and late.report(209 * period)[0]
    late.update(SafetyStatus(), 0)  # no command yet, stamped 0: every one was against a still arm
    assert integral == [0] and late.output is None and late.undone == margin + 1
    assert late(lambda: step(integral), 209 * period) == 1  # steps once to have an output, then holds
    assert late(lambda: step(integral), 210 * period) == 1

    start, integral = block()  # lockstep: t_0 (and the margin) answered before the state is heard
    for k in range(margin + 3):
        start(lambda: step(integral), k * period)
    start.update(SafetyStatus(), 0)  # the two samples after the margin were held: nothing to undo
    assert integral == [margin + 1] and start.undone == 0 and start.output == margin + 1
    running, integral = block()
    for k in range(200, 209):
        running(lambda: step(integral), k * period)
    running.update(SafetyStatus(valves_closed=False, cause="", reason="running"), 0)
    assert integral == [margin + 1] and running.undone == 0
    assert running(lambda: step(integral), 209 * period) == margin + 2  # the state heard: steps on

    silent, integral = block()  # a driver that never says anything: held from the margin on, bounded
    for k in range(200, 1200):
        silent(lambda: step(integral), k * period)
    assert integral == [margin + 1] and len(silent._unheard) == margin + 1
    assert silent.held == 1000 - margin - 1
    silent.update(SafetyStatus(), 0)
    assert integral == [0] and silent.undone == margin + 1

    in_process: Freeze[int] = Freeze()  # the in-process loops: no period, no assumption, only a hold holds
    assert [in_process(lambda k=k: k, k) for k in range(5)] == [0, 1, 2, 3, 4]


def test_a_block_says_on_diagnostics_whether_and_why_it_holds() -> None:
    """Freeze.report, the controllers' ``<node>: hold`` status: holding exactly when the block answers
    from its hold (a stop; unpowered valves after the margin), with the driver's reason."""
    from hydro.safety.hold import CLOSED_HOLD_AFTER_SAMPLES
    from hydro.safety.valves import SafetyStatus

    period = 2_000_000
    freeze: Freeze[int] = Freeze(period)
    assert freeze.report(0) == (False, "no safety_state heard yet: stepping")
    assert freeze(lambda: 1, 0) == 1 and freeze.report(CLOSED_HOLD_AFTER_SAMPLES * period)[0] is False
    holding, message = freeze.report((CLOSED_HOLD_AFTER_SAMPLES + 1) * period)
    assert holding and message.startswith("no safety_state heard yet: held unpowered")
    freeze.update(SafetyStatus(), 0)
    after = (CLOSED_HOLD_AFTER_SAMPLES + 1) * period
    for t in (0, CLOSED_HOLD_AFTER_SAMPLES * period, after):
        holding, message = freeze.report(t)
        assert holding == freeze.holds_at(t) == (t == after)
    assert "held unpowered" in message and "no valve command yet" in message
    freeze.update(SafetyStatus(valves_closed=False, cause="", reason=""), after)
    assert freeze.report(after + period) == (False, "stepping (valves open, 0 holds so far)")
    freeze.update(SafetyStatus(hold=True, cause="estop", reason="e-stop asserted by /estop"), after + period)
    assert freeze.report(after + 2 * period) == (
        True,
        "holding at the values in force: e-stop asserted by /estop",
    )
    freeze.update(SafetyStatus(valves_closed=False, cause="", reason=""), after + 3 * period)
    assert freeze.report(after + 4 * period) == (False, "stepping (valves open, 1 holds so far)")


def test_the_task_clock_stands_still_while_held_and_repeats_a_sample_identically() -> None:
    clock = HoldClock()
    seen = [clock.index(k, holding=3 <= k < 6) for k in range(10)]
    assert seen == [0, 1, 2, 2, 2, 2, 3, 4, 5, 6]
    assert clock.index(8, holding=True) == 5  # a re-sent sample gets the index it had


def test_a_restart_puts_a_block_back_as_constructed() -> None:
    """A restarted driver (hydro_bringup.restart): the new driver's states are heard from none, the block
    has no output in force (it steps once for one), and nothing of the run before can be undone or held."""
    from hydro.safety.hold import CLOSED_HOLD_AFTER_SAMPLES
    from hydro.safety.valves import SafetyStatus

    period = 5_000_000
    freeze: Freeze[int] = Freeze(period, keep=(lambda: 0, lambda _kept: None))
    freeze.update(SafetyStatus(valves_closed=True, hold=True, cause="watchdog", reason="stop"), 900 * period)
    assert freeze(lambda: 7, 901 * period) == 7 and freeze(lambda: 8, 902 * period) == 7  # held
    freeze.restart()
    assert freeze.status is None and freeze.output is None and freeze.stamp_ns is None
    assert freeze.in_force(3 * period) == (None, None)
    assert freeze(lambda: 9, 0) == 9  # the new driver's first sample steps (no state heard yet)
    assert not freeze.holds_at(CLOSED_HOLD_AFTER_SAMPLES * period)  # as at a first start: the margin,
    assert freeze.held_unpowered((CLOSED_HOLD_AFTER_SAMPLES + 1) * period)  # then held till a state
    freeze.update(SafetyStatus(), 0)  # its first state: no command yet
    assert freeze.unpowered and freeze.holds_at(10 * period) and freeze.period_ns == period
    assert freeze.holds == 1 and freeze.held == 1  # the counts go on
