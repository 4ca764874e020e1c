import json
from pathlib import Path

import numpy as np
import pytest

from agents.protocol_model import (
    CONTROL_MD_HOLDS,
    CONTROL_MD_REDRAW_ROWS,
    GAMMA_SHAKE,
    MDP,
    HoldRates,
    ModelParams,
    ModelPolicy,
    PositionRates,
    Redraw,
    ShakeCounts,
    YoungVortex,
    build_mdp,
    build_walker,
    control_md_only,
    episode_optimum,
    episode_value,
    evaluate_policy,
    main,
    policy_chain,
    relative_value_iteration,
    rule_policy,
    solve,
    stationary_distribution,
)
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.motions import Motion

ROOT = Path(__file__).resolve().parents[2]
MODELS = {"default": ModelParams, "control.md alone": control_md_only}


def two_state(p_go: float, eps_a: float, eps_b: float, r_b: float) -> MDP:
    """Two states, two actions.

    State 0: wait (stay) or go (to 1 w.p. p_go), no reward. State 1: a (reward 1, back to 0
    w.p. eps_a) or b (reward r_b, back w.p. eps_b).
    """
    P = np.zeros((2, 2, 2))
    P[0, 0] = [1.0, 0.0]
    P[1, 0] = [1.0 - p_go, p_go]
    P[0, 1] = [eps_a, 1.0 - eps_a]
    P[1, 1] = [eps_b, 1.0 - eps_b]
    rewards = np.array([[0.0, 1.0], [0.0, r_b]])
    return MDP(P, rewards, np.ones((2, 2), dtype=bool))


@pytest.mark.parametrize(
    ("eps_a", "eps_b", "r_b"),
    [(0.1, 0.5, 1.5), (0.3, 0.05, 1.2)],
)
def test_value_iteration_finds_the_analytic_optimum_of_a_two_state_chain(eps_a, eps_b, r_b):
    # going is always right; in state 1 the gain of keeping action x is r_x p / (p + eps_x)
    p = 0.2
    gains = {0: p / (p + eps_a), 1: r_b * p / (p + eps_b)}
    best = max(gains, key=gains.get)
    sol = relative_value_iteration(two_state(p, eps_a, eps_b, r_b))
    assert sol.gain == pytest.approx(gains[best], abs=1e-8)
    assert sol.gain_low <= gains[best] + 1e-12 <= sol.gain_high + 2e-12
    assert sol.policy.tolist() == [1, best]
    assert evaluate_policy(two_state(p, eps_a, eps_b, r_b), sol.policy)[0] == pytest.approx(
        gains[best], abs=1e-10
    )


def test_the_aperiodicity_transform_solves_a_periodic_chain():
    P = np.array([[[0.0, 1.0], [1.0, 0.0]]])
    mdp = MDP(P, np.array([[1.0, 0.0]]), np.ones((1, 2), dtype=bool))
    assert relative_value_iteration(mdp).gain == pytest.approx(0.5, abs=1e-9)
    with pytest.raises(ValueError, match="max_iter must be large enough"):
        relative_value_iteration(mdp, aperiodicity=0.0, max_iter=1000)


def test_policy_evaluation_matches_a_simulated_chain():
    # the rule in the default model: 1000 chains from the stationary distribution, 2000 steps
    params = ModelParams()
    walker = build_walker(params)
    mdp = build_mdp(params, walker)
    g, pi = evaluate_policy(mdp, rule_policy(params, walker))
    P, r = policy_chain(mdp, rule_policy(params, walker))
    cum = np.cumsum(P, axis=1)
    rng = np.random.default_rng(0)
    state = rng.choice(len(pi), size=1000, p=pi)
    total = np.zeros(1000)
    for _ in range(2000):
        total += r[state]
        state = np.minimum((cum[state] < rng.random(1000)[:, None]).sum(axis=1), len(pi) - 1)
    means = total / 2000
    se = means.std(ddof=1) / np.sqrt(means.size)
    assert abs(means.mean() - g) < 4 * se, (means.mean(), g, se)
    assert se < 0.01


def test_episode_value_matches_simulated_episodes_with_the_exact_command_hold():
    params = ModelParams()
    walker = build_walker(params)
    policy = rule_policy(params, walker)
    n_w = len(walker.keys)
    rows = np.arange(n_w)
    cum = np.stack(
        [
            np.cumsum(walker.transitions[policy[c * n_w : (c + 1) * n_w], rows], axis=1)
            for c in (0, 1)
        ]
    )
    reward = np.stack([walker.credited[policy[c * n_w : (c + 1) * n_w], rows, c] for c in (0, 1)])
    rng = np.random.default_rng(1)
    n, steps = 2000, 600
    command = rng.integers(0, 2, n)
    state = rng.choice(n_w, size=n, p=walker.start)
    hold, age = rng.integers(150, 301, n), np.zeros(n, dtype=int)
    total = np.zeros(n)
    for _ in range(steps):
        total += reward[command, state]
        nxt = (cum[command, state] < rng.random(n)[:, None]).sum(axis=1)
        state = np.minimum(nxt, n_w - 1)
        age += 1
        flip = age == hold
        command = np.where(flip, 1 - command, command)
        age[flip] = 0
        hold[flip] = rng.integers(150, 301, int(flip.sum()))
    frac = total / steps
    se = frac.std(ddof=1) / np.sqrt(n)
    value = episode_value(params, walker, policy)
    assert abs(frac.mean() - value) < 4 * se, (frac.mean(), value, se)


@pytest.mark.parametrize("name", MODELS)
def test_transition_rows_are_distributions_and_the_masks_hold(name):
    params = MODELS[name]()
    walker = build_walker(params)
    assert np.all(walker.transitions >= 0)
    np.testing.assert_allclose(walker.transitions.sum(axis=2), 1.0, atol=1e-12)
    np.testing.assert_allclose(build_mdp(params, walker).transitions.sum(axis=2), 1.0, atol=1e-12)
    assert walker.start.sum() == pytest.approx(1.0)
    redraws = [i for i, a in enumerate(walker.actions) if a.startswith("redraw")]
    settling = [i for i, k in enumerate(walker.keys) if k[0] == "settling"]
    assert redraws
    assert settling
    assert not walker.valid[np.ix_(redraws, settling)].any()
    assert not walker.credited[redraws].any()
    assert walker.valid[:, ~walker.decision].all()  # forced states: every action the same
    forced = walker.transitions[:, ~walker.decision]
    assert (forced == forced[:1]).all()


@pytest.mark.parametrize("name", MODELS)
def test_the_bound_is_at_least_the_rule(name):
    result = solve(MODELS[name](), episodes=False)
    assert 0.0 < result.rule <= result.bound + 1e-9 <= 1.0
    assert result.bound_bracket[0] <= result.bound <= result.bound_bracket[1]
    assert result.bound_bracket[1] - result.bound_bracket[0] < 1e-9


def test_the_episode_optimum_is_at_least_every_stationary_policy():
    params = ModelParams(command_hold_min_s=20.0, command_hold_max_s=40.0, episode_s=80.0)
    walker = build_walker(params)
    best = episode_optimum(params, walker)
    optimal = relative_value_iteration(build_mdp(params, walker)).policy
    for policy in (optimal, rule_policy(params, walker)):
        assert episode_value(params, walker, policy) <= best + 1e-12


def test_the_switch_hazard_is_per_second_of_time_in_that_motion():
    h = HoldRates(1.25, 0.33, 0.67, 0.04, 0.15)
    assert h.hazard_per_s(1) == pytest.approx(0.15 / (100 * 0.67))
    assert h.hazard_per_s(0) == pytest.approx(0.04 / (100 * 0.33))


def test_the_marginal_fit_reproduces_control_md_and_w0_ignores_position():
    s, k, hold, pr, rt, tr, c, w = CONTROL_MD_REDRAW_ROWS[9]
    row = {"p_rot": pr, "p_rot_from_t": rt, "p_t_from_rot": tr, "p_rot_centre": c, "p_rot_wall": w}
    table = np.array(Redraw.from_marginals(s, k, hold, **row).p_rot)
    pi_t = ((1 - tr) - pr) / ((1 - tr) - rt)
    x_w = (c - pr) / (c - w)
    np.testing.assert_allclose(table @ [1 - x_w, x_w], [rt, 1 - tr], atol=1e-9)
    np.testing.assert_allclose([pi_t, 1 - pi_t] @ table, [c, w], atol=1e-9)
    flat = np.array(Redraw.from_marginals(s, k, hold, **row, position_weight=0.0).p_rot)
    np.testing.assert_allclose(flat, [[rt, rt], [1 - tr, 1 - tr]], atol=1e-9)


def test_the_embedded_tables_are_control_md_s_data():
    data = json.loads((ROOT / "docs/figures/control_physics.json").read_text())
    persistence = {r["gamma"]: r for r in data["persistence"]}
    for h in CONTROL_MD_HOLDS:
        r = persistence[h.gamma]
        measured = [r["translation"], r["rotation"], r["translation_to_rotation_per_100s"]]
        measured.append(r["rotation_to_translation_per_100s"])
        embedded = [h.translation, h.rotation, h.t_to_r_per_100s, h.r_to_t_per_100s]
        np.testing.assert_allclose(embedded, measured, atol=0.005 + 1e-9)
    keys = ("p_rotation", "p_rotation_from_translation", "p_translation_from_rotation")
    keys += ("p_rotation_centre", "p_rotation_near_wall")
    redraws = {(r["stop_s"], r["shake_s"], r["hold_gamma"]): r for r in data["redraws"]}
    for s, k, hold, *values in CONTROL_MD_REDRAW_ROWS:
        measured = [redraws[(s, k, hold)][key] for key in keys]
        np.testing.assert_allclose(values, measured, atol=0.005 + 1e-9)


def test_model_policy_applies_the_rule_s_actions_on_the_env_s_arrays():
    def info(command, mode, t):
        return {
            "commanded_motion": np.array([command]),
            "mode": np.array([mode]),
            "time": np.array([t]),
        }

    wall = np.array([[0.9, 0.0]], dtype=np.float32)
    params = ModelParams()
    driver = ModelPolicy(params, rule_policy(params, build_walker(params)), 6.0, 0.1)
    driver.reset([0])
    shake = driver(wall, info(Motion.SPIN, Mode.TRANSLATION, 0.0))
    assert shake[0, 0] == pytest.approx(1.0)  # Gamma 6
    driver.reset([0])
    hold = driver(wall, info(Motion.TRANSLATE, Mode.TRANSLATION, 0.0))
    assert hold[0, 0] == pytest.approx(0.0)  # Gamma 3
    # without the sustained shake the rule's stand-in is a 3 s shake, then 1 s at 1.5
    params = control_md_only()
    driver = ModelPolicy(params, rule_policy(params, build_walker(params)), 6.0, 0.1)
    driver.reset([0])
    gammas = [
        3.0 * (1.0 + driver(wall, info(Motion.SPIN, Mode.TRANSLATION, 0.1 * k))[0, 0])
        for k in range(40)
    ]
    np.testing.assert_allclose(gammas, [GAMMA_SHAKE] * 30 + [1.5] * 10, atol=1e-6)


def test_the_command_line_prints_and_writes_the_numbers(tmp_path, capsys):
    out = tmp_path / "model.json"
    result = main(["--no-sensitivity", "--no-episodes", "--out", str(out)])
    assert "the bound" in capsys.readouterr().out
    written = json.loads(out.read_text())
    assert written["result"]["bound"] == pytest.approx(result["result"]["bound"])
    assert written["result"]["rule"] <= written["result"]["bound"]


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: HoldRates(1.0, 1.2, 0.0, 0.0, 0.0), "translation must be a probability"),
        (lambda: HoldRates(1.0, 0.0, 1.0, 0.1, 0.0), r"translation \(it has switches"),
        (lambda: Redraw(0, 0, 1.5, ((0, 0), (0, 0))), "shake_s must be a finite number > 0"),
        (lambda: Redraw(0, 1, 1.5, ((0.5, 1.5), (0, 0))), r"p_rot\[0\]\[1\] must be a prob"),
        (lambda: Redraw(0, 1, 1.5, ((0.5,), (0,))), "p_rot must be a 2 x 2 table"),
        (
            lambda: Redraw.from_marginals(
                0,
                1,
                1.5,
                p_rot=0.3,
                p_rot_from_t=0.1,
                p_t_from_rot=0.4,
                p_rot_centre=0.4,
                p_rot_wall=0.2,
                position_weight=2.0,
            ),
            "position_weight must be a probability",
        ),
        (
            lambda: PositionRates((3.0, 1.0), (0, 0), (0, 0), (0, 0), (0, 0)),
            "gammas must be a non-empty increasing tuple",
        ),
        (
            lambda: PositionRates(translate_to_centre=(0.1,)),
            r"len\(translate_to_centre\) must be len\(gammas\) = 3",
        ),
        (lambda: PositionRates(scale=-1.0), "scale must be a finite number >= 0"),
        (lambda: YoungVortex(to_established=0.0), "to_established must be a finite number > 0"),
        (lambda: ShakeCounts(counts={}), "counts must be a mapping with a row for the shake"),
        (
            lambda: ShakeCounts(counts={(6.0, 0, 0): (0, 0, 0, 0, 0, 0)}),
            "six non-negative integers",
        ),
        (lambda: ModelParams(settle_s=0.5), "settle_s must be a whole number of 1 s steps"),
        (
            lambda: ModelParams(command_hold_min_s=300.0, command_hold_max_s=150.0),
            "command_hold_max_s must be >= command_hold_min_s = 300",
        ),
        (lambda: ModelParams(start_p_rot=-0.1), "start_p_rot must be a probability"),
        (lambda: ModelParams(holds=()), "holds must be a non-empty tuple"),
        (lambda: ModelParams(step_s=0.0), "step_s must be a finite number > 0"),
        (lambda: ModelParams().hold_index(7.0), "gamma must be one of"),
        (
            lambda: rule_policy(control_md_only(), build_walker(control_md_only()), shake_s=2.0),
            "shake_s must be the shake of a re-draw without stop",
        ),
        (
            lambda: MDP(np.ones((1, 2, 2)), np.zeros((1, 2)), np.ones((1, 2), dtype=bool)),
            "transitions must be non-negative with every row summing to 1",
        ),
        (
            lambda: MDP(np.ones((1, 2, 2)) / 2, np.zeros((1, 2)), np.zeros((1, 2), dtype=bool)),
            "valid must be True for at least one action in every state",
        ),
        (
            lambda: relative_value_iteration(two_state(0.2, 0.1, 0.1, 1.0), aperiodicity=1.0),
            r"aperiodicity must be a number in \[0, 1\)",
        ),
        (lambda: stationary_distribution(np.eye(2)), "unichain"),
        (
            lambda: policy_chain(
                MDP(
                    np.ones((2, 2, 2)) / 2,
                    np.zeros((2, 2)),
                    np.array([[True, True], [False, True]]),
                ),
                np.array([1, 1]),
            ),
            "policy must be an allowed action in every state",
        ),
    ],
)
def test_bad_input_is_rejected_with_a_message_naming_it(make, message):
    with pytest.raises(ValueError, match=message):
        make()
