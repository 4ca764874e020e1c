import math
from types import SimpleNamespace

import numpy as np
import pytest

from agents.baselines import (
    NudgeFeedback,
    PulseUntilMode,
    ShakeUntilMotion,
    ShakeWhileWrong,
    TrapAtTarget,
    random_gamma,
    schedule_baseline,
)
from agents.protocol import (
    EvalProtocol,
    ModesMeter,
    MotionMeter,
    ShuttleMeter,
    beats,
    evaluate,
    gamma_controls,
    run_episodes,
    summarize,
)
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.motions import Motion
from cilia_envs.schedules import Constant, PulseTrain

SHORT = {"max_episode_steps": 30}


def test_summary_is_the_student_t_interval():
    s = summarize({"x": np.array([1.0, 2.0, 3.0])})["x"]
    assert s["mean"] == 2.0
    assert s["std"] == 1.0
    assert s["ci95"] == pytest.approx(4.302652729911275 / math.sqrt(3))
    assert s["n"] == 3


@pytest.mark.parametrize("batch", [2, 3])
def test_protocol_replays_under_its_seeds_whatever_the_batch(batch):
    protocol = EvalProtocol(n_episodes=3, seed=50, batch=batch)
    first, _ = run_episodes(random_gamma(0.5), "CiliaWalker2D-v0", SHORT, protocol)
    again, _ = run_episodes(random_gamma(0.5), "CiliaWalker2D-v0", SHORT, protocol)
    reference, _ = run_episodes(
        random_gamma(0.5), "CiliaWalker2D-v0", SHORT, EvalProtocol(n_episodes=3, seed=50, batch=1)
    )
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
        np.testing.assert_array_equal(first[key], reference[key])
    assert np.unique(first["mean_gamma"]).size == 3  # each episode draws its own schedule


def test_other_seeds_give_other_episodes():
    protocols = [EvalProtocol(n_episodes=2, seed=s, batch=2) for s in (0, 10)]
    runs = [run_episodes(random_gamma(0.5), "CiliaWalker2D-v0", SHORT, p)[0] for p in protocols]
    assert not np.array_equal(runs[0]["gamma_energy"], runs[1]["gamma_energy"])


def test_constant_gamma_energy_and_mean():
    result = evaluate(
        "c",
        schedule_baseline(Constant(3.0)),
        "CiliaWalker1D-v0",
        SHORT,
        EvalProtocol(n_episodes=2, batch=2),
    )
    assert result.summary["mean_gamma"]["mean"] == pytest.approx(3.0, rel=1e-6)
    assert result.summary["gamma_energy"]["mean"] == pytest.approx(9.0 * 30 * 0.1, rel=1e-6)
    assert len(result.trace.gamma) == 30
    assert result.to_dict()["episodes"]["return"] == result.episodes["return"]


def _modes_meter(hold_s=0.3):
    info = {
        "commanded_mode": np.array([Mode.TRANSLATION]),
        "mode": np.array([Mode.STATIC]),
        "gamma": np.array([1.0]),
    }
    meter = ModesMeter(1, 0.1, np.zeros((1, 10)), info, EvalProtocol(success_hold_s=hold_s))
    return meter, info


def _feed(meter, info, commands, modes):
    for command, mode in zip(commands, modes, strict=True):
        step = {**info, "commanded_mode": np.array([command]), "mode": np.array([mode])}
        meter.update(np.zeros((1, 10)), np.zeros(1), step, np.ones(1, dtype=bool))
    return meter.results()


def test_a_switch_counts_once_after_the_command_changes_and_the_mode_holds():
    meter, info = _modes_meter()
    T, CW = Mode.TRANSLATION, Mode.ROTATION_CW
    # command T for 3 intervals (the walker translates: no switch, nothing was asked), then CW:
    # the walker reaches CW after one interval and holds it 4 intervals (>= 3 = 0.3 s).
    commands = [T, T, CW, CW, CW, CW, CW, CW]
    modes = [T, T, T, T, CW, CW, CW, CW]
    out = _feed(meter, info, commands, modes)
    assert out["commands"][0] == 1
    assert out["switches"][0] == 1
    # in force: T T T CW CW CW CW CW (the command reported after an interval rules the next)
    assert out["commanded_fraction"][0] == pytest.approx(7 / 8)


def test_a_mode_held_too_briefly_is_no_switch():
    meter, info = _modes_meter()
    T, CCW = Mode.TRANSLATION, Mode.ROTATION_CCW
    out = _feed(meter, info, [CCW, CCW, CCW, CCW, CCW], [T, CCW, CCW, T, CCW])
    assert out["commands"][0] == 1
    assert out["switches"][0] == 0


def test_switch_time_is_the_median_delay_with_unmet_changes_as_lower_bounds():
    meter, info = _modes_meter(hold_s=0.2)  # 2 intervals make a success
    T, CW, CCW = Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW
    # change 1 (CW, in force from interval 2): CW from interval 4 -> delay 0.2 s;
    # change 2 (CCW, in force over intervals 8-11): never met -> 0.4 s (a lower bound);
    # change 3 (T, from interval 12): met at once -> 0.0 s; change 4, unmet at the end: left out
    commands = [T, CW, CW, CW, CW, CW, CW, CCW, CCW, CCW, CCW, T, T, T, CW, CW]
    modes = [T, T, T, T, CW, CW, CW, CW, CW, CW, CW, T, T, T, T, T]
    out = _feed(meter, info, commands, modes)
    assert out["commands"][0] == 4
    assert out["switches"][0] == 2
    assert out["switch_success"][0] == pytest.approx(0.5)
    assert out["switch_time"][0] == pytest.approx(np.median([0.2, 0.4, 0.0]))


def test_motion_meter_counts_either_rotation_sense_as_spin():
    info = {
        "commanded_motion": np.array([Motion.TRANSLATE]),
        "mode": np.array([Mode.STATIC]),
        "gamma": np.array([1.0]),
    }
    meter = MotionMeter(1, 0.1, np.zeros((1, 10)), info, EvalProtocol(success_hold_s=0.2))
    S, TR = Motion.SPIN, Motion.TRANSLATE
    commands = [TR, TR, S, S, S, S]
    modes = [Mode.TRANSLATION] * 4 + [Mode.ROTATION_CCW, Mode.ROTATION_CW]
    for command, mode in zip(commands, modes, strict=True):
        step = {**info, "commanded_motion": np.array([command]), "mode": np.array([mode])}
        meter.update(np.zeros((1, 10)), np.zeros(1), step, np.ones(1, dtype=bool))
    out = meter.results()
    # in force: TR TR TR S S S (the command reported after an interval rules the next): the
    # translation of interval 3 misses SPIN, either rotation sense meets it
    assert out["commanded_fraction"][0] == pytest.approx(5 / 6)
    assert out["switches"][0] == 1
    assert out["commands"][0] == 1
    assert out["switch_time"][0] == pytest.approx(0.1)


def test_summary_leaves_out_undefined_episodes():
    s = summarize({"x": np.array([1.0, np.nan, 3.0]), "y": np.array([np.nan, np.nan])})
    assert s["x"]["mean"] == 2.0
    assert s["x"]["n"] == 2
    assert math.isnan(s["y"]["mean"])
    assert s["y"]["n"] == 0


def test_shuttle_meter_counts_arrivals():
    info = {
        "target_end": np.array([1]),
        "mode": np.array([Mode.TRANSLATION]),
        "gamma": np.array([2.0]),
    }
    meter = ShuttleMeter(1, 0.1, np.array([[0.0, 0.0, 1.0]]), info, EvalProtocol())
    x = 0.0
    for target, dx in [(1, 0.05), (-1, 0.05), (-1, 0.05), (1, -0.05)]:
        step = {**info, "target_end": np.array([target])}
        x += dx  # the direction is read from obs[:, 0], not from a velocity entry
        meter.update(np.array([[x, 0.0, target]]), np.zeros(1), step, np.ones(1, dtype=bool))
    out = meter.results()
    assert out["switches"][0] == 2  # two arrivals reversed the command
    assert out["commanded_fraction"][0] == pytest.approx(3 / 4)  # the third went the wrong way


def test_beats_needs_a_margin_larger_than_both_intervals():
    a = evaluate(
        "a",
        schedule_baseline(Constant(2.5)),
        "CiliaWalker1D-v0",
        SHORT,
        EvalProtocol(n_episodes=3, batch=3),
    )
    assert not beats(a, a)


def _fake_venv(n_actions):
    """What the heuristics' factories read of a vector env: gamma_max and the action shape."""
    return SimpleNamespace(
        unwrapped=SimpleNamespace(gamma_max=6.0),
        single_action_space=SimpleNamespace(shape=(n_actions,)),
    )


def test_feedback_heuristics_follow_the_command():
    Venv = _fake_venv(4)
    nudge = NudgeFeedback.factory()(Venv)
    obs = np.zeros((3, 10), np.float32)
    obs[:, 0:2] = [0.5, 0.0]
    obs[:, 6] = 0.2
    info = {
        "commanded_mode": np.array([Mode.ROTATION_CCW, Mode.ROTATION_CW, Mode.TRANSLATION]),
        "mode": np.array([Mode.TRANSLATION] * 2 + [Mode.ROTATION_CCW]),
    }
    act = nudge(obs, info)
    np.testing.assert_allclose(act[:, 3], [1.0, -1.0, -1.0])  # spin up, spin up, brake
    np.testing.assert_allclose(act[2, 1:3], [-1.0, 0.0])  # push towards the centre
    np.testing.assert_allclose(act[:2, 1:3], 0.0)
    pulse = PulseUntilMode(6.0, 1, hold=3.0, peak=6.0, base=0.0, burst_s=1.0, settle_s=1.0)
    pulse.reset([0, 1])
    gamma = []
    for t in (0.0, 0.5, 1.5, 2.5):
        info = {
            "commanded_mode": np.array([Mode.TRANSLATION] * 2),
            "time": np.full(2, t),
            "mode": np.array([Mode.TRANSLATION, Mode.STATIC]),
        }
        gamma.append(3.0 * (pulse(None, info)[:, 0] + 1.0))
    np.testing.assert_allclose(np.array(gamma)[:, 0], 3.0)  # in the mode: hold
    np.testing.assert_allclose(np.array(gamma)[:, 1], [6.0, 6.0, 0.0, 6.0])  # burst, settle


def test_pulse_train_baseline_runs_on_the_vector_env():
    protocol = EvalProtocol(n_episodes=2, batch=2)
    schedule = PulseTrain(1.0, 5.0, period=1.0, width=0.5)
    result = evaluate("p", schedule_baseline(schedule), "CiliaWalker2D-v0", SHORT, protocol)
    assert result.summary["mean_gamma"]["mean"] == pytest.approx(3.0, rel=1e-6)
    np.testing.assert_allclose(sorted(set(np.round(result.trace.gamma, 5))), [1.0, 5.0])


def test_trap_at_target_holds_at_the_commanded_end_and_travels_elsewhere():
    policy = TrapAtTarget.factory(travel=3.0, hold=1.0, reach=0.9)(_fake_venv(1))
    obs = np.array([[0.95, 0.0], [-0.95, 0.0], [-0.95, 0.0], [0.5, 0.0]], np.float32)
    info = {"target_end": np.array([1, 1, -1, 1])}
    gamma = (policy(obs, info)[:, 0] + 1.0) / 2.0 * 6.0
    np.testing.assert_allclose(gamma, [1.0, 3.0, 1.0, 3.0], rtol=1e-6)


def test_shake_until_motion_holds_while_met_and_cycles_stop_shake_settle_while_missed():
    policy = ShakeUntilMotion.factory(
        hold_translate=3.0, hold_spin=1.5, patience_s=1.0, stop_s=1.0, shake_s=2.0, settle_s=1.0
    )(_fake_venv(1))
    policy.reset([0, 1])
    gammas = []
    for t in np.arange(0.0, 7.0, 0.5):
        info = {
            "commanded_motion": np.array([Motion.TRANSLATE, Motion.SPIN]),
            "mode": np.array([Mode.TRANSLATION, Mode.TRANSLATION]),
            "time": np.full(2, t),
        }
        gammas.append(3.0 * (policy(None, info)[:, 0] + 1.0))
    gammas = np.array(gammas)
    np.testing.assert_allclose(gammas[:, 0], 3.0)  # translating as commanded: hold
    # spin missed from t = 0: hold until the patience (1 s) is over, then the 4 s cycle
    # stop (1 s) / shake (2 s) / settle at the spin hold (1 s), repeated
    expected = [1.5, 1.5, 1.5, 0.0, 6.0, 6.0, 6.0, 6.0, 1.5, 1.5, 0.0, 0.0, 6.0, 6.0]
    np.testing.assert_allclose(gammas[:, 1], expected)


def test_shake_while_wrong_shakes_only_the_walkers_doing_the_other_motion():
    policy = ShakeWhileWrong.factory(hold_translate=3.0, hold_spin=1.2)(_fake_venv(1))
    T, S = Motion.TRANSLATE, Motion.SPIN
    info = {
        "commanded_motion": np.array([T, T, T, S, S, S]),
        "mode": np.array(
            [
                Mode.TRANSLATION,
                Mode.ROTATION_CW,
                Mode.STATIC,
                Mode.ROTATION_CCW,
                Mode.TRANSLATION,
                Mode.STATIC,
            ]
        ),
    }
    gamma = 3.0 * (policy(None, info)[:, 0] + 1.0)
    np.testing.assert_allclose(gamma, [3.0, 6.0, 3.0, 1.2, 6.0, 1.2], rtol=1e-6)


def test_run_names_say_whether_a_run_was_warm_started():
    from agents.evaluation import run_name

    plain = {"algo": "ppo", "n_timesteps": 1_000_000, "seed": 2}
    assert run_name(plain, "f") == "PPO (1,000,000 steps, seed 2; f)"
    warm = {**plain, "n_timesteps": 300_000, "warm_start": "shake-while-wrong"}
    expected = "PPO warm-started from shake-while-wrong (300,000 steps, seed 2; f)"
    assert run_name(warm, "f") == expected
    clone = {**warm, "n_timesteps": 0}
    assert run_name(clone, "f") == "behaviour clone of shake-while-wrong (PPO policy, seed 2; f)"


class _StopAndGo:
    """Gamma 3 for 20 intervals, then 0 for 20 (a parked walker half of the time)."""

    def __init__(self, venv):
        self.n, self.t = venv.num_envs, 0

    def __call__(self, obs, info):
        self.t += 1
        a = 0.0 if (self.t // 20) % 2 == 0 else -1.0
        return np.full((self.n, 1), a, np.float32)


def test_the_meter_counts_exactly_what_the_reward_credits():
    """No costs: the return is the number of credited intervals, parked ones excluded."""
    protocol = EvalProtocol(n_episodes=4, seed=7, batch=4)
    kwargs = {"max_episode_steps": 300, "gamma_cost": 0.0, "init": "aligned"}
    episodes, trace = run_episodes(_StopAndGo, "CiliaWalker2D-v0", kwargs, protocol)
    np.testing.assert_allclose(episodes["return"], episodes["commanded_fraction"] * 300)
    assert episodes["return"].max() > 0  # some intervals were credited
    parked = np.array(trace.gamma) == 0.0
    labelled = np.isin(trace.mode, [Mode.TRANSLATION, Mode.ROTATION_CW, Mode.ROTATION_CCW])
    assert np.any(parked & labelled)  # coasting intervals kept a label, and were not counted


def test_an_undriven_interval_is_not_in_the_commanded_mode():
    info = {
        "commanded_motion": np.array([Motion.TRANSLATE] * 2),
        "mode": np.array([Mode.TRANSLATION] * 2),
        "gamma": np.array([0.5, 3.0]),
        "driven": np.array([False, True]),
    }
    meter = MotionMeter(2, 0.1, np.zeros((2, 10)), info, EvalProtocol())
    meter.update(np.zeros((2, 10)), np.zeros(2), info, np.ones(2, dtype=bool))
    np.testing.assert_array_equal(meter.results()["commanded_fraction"], [0.0, 1.0])


def test_the_paired_difference_is_scipys_paired_t_interval():
    from scipy import stats

    from agents.protocol import paired_difference

    rng = np.random.default_rng(3)
    base = rng.uniform(0.3, 0.9, 40)
    a = {"protocol": {"seed": 1}, "episodes": {"commanded_fraction": base + 0.05}}
    b = {
        "protocol": {"seed": 1},
        "episodes": {"commanded_fraction": base + rng.normal(0, 0.02, 40)},
    }
    got = paired_difference(a, b)
    diff = np.asarray(a["episodes"]["commanded_fraction"]) - b["episodes"]["commanded_fraction"]
    low, high = stats.ttest_rel(
        a["episodes"]["commanded_fraction"], b["episodes"]["commanded_fraction"]
    ).confidence_interval(0.95)
    assert got["mean"] == pytest.approx(diff.mean())
    assert got["ci95"] == pytest.approx((high - low) / 2)
    with pytest.raises(ValueError, match="same episodes"):
        paired_difference(a, {**b, "protocol": {"seed": 2}})


def test_gamma_controls_reads_the_walker_envs_settings():
    import gymnasium as gym

    venv = gym.make_vec(
        "CiliaWalker2D-v0", num_envs=2, vectorization_mode="vector_entry_point", control_dt=0.2
    )
    nudged = gym.make_vec(
        "CiliaWalker2D-v0", num_envs=2, vectorization_mode="vector_entry_point", nudges=True
    )
    assert gamma_controls(venv) == (venv.unwrapped.config.gamma_max, 0.2, 1)
    assert gamma_controls(nudged)[2] == 4  # Gamma, the force (x, y) and the torque
