import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from agents.baselines import ShakeWhileWrong
from agents.fitted_model import (
    MOTION_CLASSES,
    POSITIONS,
    Abstraction,
    Counts,
    TablePolicy,
    best_table,
    collect,
    fit_walker,
    iterate,
    load_table,
    main,
    rule_table,
    save_table,
    score_against_rule,
    solve_fitted,
)
from agents.protocol_model import MDP, ModelParams, episode_value
from cilia_envs.analysis.modes import Mode

SMALL = Abstraction(levels=(0.0, 3.0, 6.0), age_edges_s=(5.0,))


def decode(a: Abstraction, z: int) -> tuple[int, int, int, int]:
    """``(motion, position, age bucket, last)`` of index ``z``, written out independently."""
    z, last = divmod(z, a.n_levels)
    z, age = divmod(z, a.n_ages)
    motion, position = divmod(z, len(POSITIONS))
    return motion, position, age, last


def test_index_and_names_follow_the_documented_order():
    a = Abstraction()
    assert a.n_states == 3 * 2 * 4 * 6 == len(a.names())
    z = a.index(
        np.array([-1, 0, 1]),
        np.array([True, False, True]),
        np.array([0.5, 2.0, 40.0]),
        np.array([5, 0, 3]),
    )
    assert [decode(a, int(i)) for i in z] == [(2, 0, 0, 5), (0, 1, 1, 0), (1, 0, 3, 3)]
    assert a.names()[z[0]] == "neither, centre, age 0-2 s, last 6"
    assert a.names()[z[2]] == "spin, centre, age 30-inf s, last 3"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"levels": (1.0,)}, "levels"),
        ({"age_edges_s": (3.0, 2.0)}, "age_edges_s"),
        ({"centre_radius": 1.5}, "centre_radius"),
        ({"decision_s": 0.0}, "decision_s"),
    ],
)
def test_bad_abstractions_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Abstraction(**kwargs)


def test_the_rule_table_is_shake_while_wrong_in_every_state():
    a = Abstraction()
    table = rule_table(a)
    rule = ShakeWhileWrong(6.0, 1)
    modes = {0: Mode.TRANSLATION, 1: Mode.ROTATION_CW, 2: Mode.STATIC}
    for c in (0, 1):
        for z in range(a.n_states):
            motion = decode(a, z)[0]
            info = {"commanded_motion": np.array([c]), "mode": np.array([modes[motion]])}
            gamma = (rule(np.zeros((1, 4)), info)[0, 0] + 1.0) * 3.0
            assert a.levels[table[c * a.n_states + z]] == pytest.approx(gamma, abs=1e-6)


def sampled_counts(P, credit, n, rng):
    """Counts of ``n`` decisions per (action, state) drawn from a known chain."""
    counts = Counts(SMALL)
    A, Z, _ = P.shape
    for a in range(A):
        for z in range(Z):
            after = rng.choice(Z, size=n, p=P[a, z])
            counts.add(np.full(n, z), np.full(n, a), np.tile(credit[a, z], (n, 1)), after)
    counts.add_starts(np.array([0, 0, 1]))
    return counts


def test_the_fit_recovers_a_known_chain_and_its_credit():
    rng = np.random.default_rng(0)
    A, Z = SMALL.n_levels, SMALL.n_states
    P = rng.dirichlet(np.ones(Z), size=(A, Z))
    credit = rng.random((A, Z, 2))
    walker = fit_walker(sampled_counts(P, credit, 4000, rng))
    # each probability within 5 binomial errors of a 4000-sample estimate
    assert np.all(np.abs(walker.transitions - P) < 5 * np.sqrt(P * (1 - P) / 4000) + 1e-12)
    np.testing.assert_allclose(walker.credited, credit)
    np.testing.assert_allclose(walker.start, np.eye(Z)[[0, 0, 1]].mean(axis=0))
    assert walker.valid.all()
    assert np.allclose(walker.transitions.sum(axis=2), 1.0)


def test_rare_pairs_are_not_allowed_and_states_never_left_restart_the_episode():
    counts = Counts(SMALL)
    counts.add(np.full(30, 4), np.zeros(30, int), np.ones((30, 2)), np.full(30, 7))
    counts.add(np.full(3, 4), np.ones(3, int), np.ones((3, 2)), np.full(3, 9))
    counts.add_starts(np.array([4]))
    walker = fit_walker(counts, min_visits=20)
    assert walker.valid[:, 4].tolist() == [True, False, False]
    assert walker.transitions[0, 4, 7] == 1.0
    sparse = fit_walker(counts, min_visits=40)  # seen less often under every action
    assert sparse.valid[:, 4].tolist() == [True, False, False]  # keeps its most counted one
    never_left = 7
    assert walker.valid[:, never_left].all()
    np.testing.assert_array_equal(
        walker.transitions[:, never_left], np.eye(SMALL.n_states)[[4] * 3]
    )
    assert not walker.credited[:, never_left].any()
    with pytest.raises(ValueError, match="min_visits"):
        fit_walker(counts, min_visits=0)
    with pytest.raises(ValueError, match="episode start"):
        fit_walker(Counts(SMALL))


def test_best_table_is_the_analytic_optimum_of_a_two_state_chain():
    # state 0: wait (stay) or go (to 1 w.p. 0.2); state 1: a (reward 1, leaves w.p. 0.1) or
    # b (reward 1.5, leaves w.p. 0.5)
    P = np.zeros((2, 2, 2))
    P[0, 0], P[1, 0] = [1.0, 0.0], [0.8, 0.2]
    P[0, 1], P[1, 1] = [0.1, 0.9], [0.5, 0.5]
    rewards = np.array([[0.0, 1.0], [0.0, 1.5]])
    table = best_table(MDP(P, rewards, np.ones((2, 2), bool)), discount=0.99)
    # long horizon: a keeps the walker in state 1 (gain 1 * 0.2/0.3 = 0.667 > 1.5 * 0.2/0.7)
    assert table.tolist() == [1, 0]
    table = best_table(MDP(P, rewards, np.ones((2, 2), bool)), discount=0.1)
    assert table.tolist() == [1, 1]  # myopic: the larger immediate reward
    with pytest.raises(ValueError, match="discount"):
        best_table(MDP(P, rewards, np.ones((2, 2), bool)), discount=1.0)


def test_the_age_aware_optimum_bounds_every_table_in_the_fitted_model():
    rng = np.random.default_rng(1)
    A, Z = SMALL.n_levels, SMALL.n_states
    P = rng.dirichlet(0.3 * np.ones(Z), size=(A, Z))
    walker = fit_walker(sampled_counts(P, rng.random((A, Z, 2)), 200, rng))
    params = ModelParams()
    _, values = solve_fitted(walker, np.zeros(2 * Z, dtype=np.int64), params)
    assert values.table == pytest.approx(episode_value(params, walker, np.zeros(2 * Z, int)))
    assert values.optimum >= values.best_table - 1e-12
    for _ in range(20):
        other = rng.integers(A, size=2 * Z)
        assert episode_value(params, walker, other) <= values.optimum + 1e-12


def test_a_table_played_on_the_env_counts_every_decision():
    a = Abstraction()
    counts, mean, _ = collect(
        rule_table(a), a, episodes=3, seed=5, epsilon=0.5, env_kwargs={"max_episode_steps": 200}
    )
    # 200 intervals = 20 decisions of 1 s; the last one is not closed by a next decision
    assert counts.starts.sum() == 3
    assert counts.visits.sum() == 3 * 19
    per_state = counts.credit.sum(axis=2)
    assert np.all(per_state <= counts.visits + 1e-9)  # a decision credits one command at most
    assert 0.0 <= mean <= 1.0
    action, _, after = np.nonzero(counts.transitions)
    assert all(decode(a, z)[3] == u for u, z in zip(action, after, strict=True))
    first = np.flatnonzero(counts.starts)
    # a reset walker is static (neither), at the centre, its motion 0 s old, last level 0
    assert all(decode(a, int(z)) == (MOTION_CLASSES.index("neither"), 0, 0, 0) for z in first)


def test_the_policy_refuses_bad_tables_and_decisions():
    a = Abstraction()
    with pytest.raises(ValueError, match="table"):
        TablePolicy(a, np.zeros(3, int), 6.0, 0.1)
    with pytest.raises(ValueError, match="decision_s"):
        TablePolicy(
            Abstraction(decision_s=0.15), rule_table(Abstraction(decision_s=0.15)), 6.0, 0.1
        )
    with pytest.raises(ValueError, match="epsilon"):
        TablePolicy(a, rule_table(a), 6.0, 0.1, epsilon=2.0)


def test_main_writes_each_round(tmp_path, monkeypatch, capsys):
    out = tmp_path / "r.json"
    import agents.fitted_model as fm

    real = fm.collect
    monkeypatch.setattr(
        fm,
        "collect",
        lambda *args, **kw: real(*args, **{**kw, "env_kwargs": {"max_episode_steps": 300}}),
    )
    main(
        [
            "--rounds",
            "2",
            "--episodes",
            "4",
            "--eval-episodes",
            "2",
            "--min-visits",
            "1",
            "--out",
            str(out),
        ]
    )
    written = json.loads(out.read_text())
    rounds = written["rounds"]
    assert [r["index"] for r in rounds] == [0, 1]
    assert rounds[1]["decisions"] > rounds[0]["decisions"]
    assert set(written["on_policy_check"]) == {"rule", "last best table"}
    printed = capsys.readouterr().out
    assert "round 1" in printed
    assert "on-policy check, rule" in printed


def test_a_saved_table_reads_back_and_a_bad_one_is_refused(tmp_path):
    a = Abstraction(age_edges_s=(1.0, 4.0))
    save_table(tmp_path / "t.json", a, rule_table(a))
    again, table = load_table(tmp_path / "t.json")
    assert again == a
    np.testing.assert_array_equal(table, rule_table(a))
    (tmp_path / "bad.json").write_text(json.dumps({"abstraction": asdict(a), "table": [0, 1]}))
    with pytest.raises(ValueError, match="levels"):
        load_table(tmp_path / "bad.json")
    (tmp_path / "other.json").write_text("{}")
    with pytest.raises(ValueError, match="save_table"):
        load_table(tmp_path / "other.json")


def test_the_committed_table_is_a_table_of_the_default_abstraction():
    path = Path(__file__).resolve().parents[2] / "agents/models/fitted_tables/CiliaWalker2D-v0"
    abstraction, table = load_table(path / "table.json")
    assert abstraction == Abstraction()
    assert table.shape == (2 * abstraction.n_states,)


def test_the_table_is_scored_against_the_rule_on_the_same_episodes():
    a = Abstraction()
    score = score_against_rule(rule_table(a), a, seed=3, episodes=2)
    # the table decides every 1 s, the rule every interval: they differ, yet on the same
    # episodes the paired difference is their difference of means
    assert score["paired"][0] == pytest.approx(score["table"][0] - score["rule"][0])
    assert all(0.0 <= score[k][0] <= 1.0 for k in ("table", "rule"))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rounds": 0}, "rounds"),
        ({"episodes": 0}, "episodes"),
        ({"eval_episodes": 1.5}, "eval_episodes"),
        ({"window": 0}, "window"),
        ({"epsilon": -0.1}, "epsilon"),
    ],
)
def test_iterate_refuses_bad_arguments_before_any_episode(kwargs, message):
    with pytest.raises(ValueError, match=message):
        iterate(**kwargs)


def test_the_script_refuses_a_bad_output_or_table_in_one_line(tmp_path):
    import subprocess
    import sys

    folder = tmp_path / "a_folder"
    folder.mkdir()
    root = Path(__file__).resolve().parents[2]
    for args, message in (
        (["--out", str(folder)], "--out"),
        (["--table", str(tmp_path / "missing.json")], "save_table"),
        (["--rounds", "0"], "rounds"),
    ):
        done = subprocess.run(
            [sys.executable, "agents/fitted_model.py", *args],
            cwd=root,
            env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert done.returncode == 2
        assert done.stderr.startswith("agents/fitted_model.py: error:")
        assert message in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1
