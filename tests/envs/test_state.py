"""get_state / set_state: a restored env replays the original continuation bit for bit."""

import copy
import dataclasses
import pickle
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest

import cilia_envs
from cilia_envs import swarm_v0
from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.state import STATE_VERSION, EnvState
from cilia_envs.envs.tasks import ModeSwitchTask, ShuttleTask, Task
from cilia_envs.physics.vibration import VibrationMap


class SubclassedMap(VibrationMap):
    """Not a VibrationMap by type: the envs compute its controls in NumPy."""


@dataclass
class CountingTask(Task):
    """A user's NumPy task with Python state of its own (a counter) and random draws."""

    STATE_FIELDS: ClassVar[tuple[str, ...]] = (*Task.STATE_FIELDS, "calls", "draws")
    name = "counting"
    n_obs = 1
    calls: int = 0
    draws: list = dataclasses.field(default_factory=list)

    def step(self, core, active):
        self.calls += 1
        self.draws.append(float(core.rngs[0].random()))
        return np.full(active.shape[0], self.draws[-1] + self.calls), np.zeros_like(active)

    def observe(self, n_envs):
        return np.full((n_envs, 1), self.draws[-1] if self.draws else 0.0)

    def obs_bounds(self):
        return np.zeros(1), np.ones(1)


#: Tasks that act within a few steps: the shuttle flips at 5% of the way, the command changes
#: every 0.2-0.4 s.
QUICK_SHUTTLE = ShuttleTask(reach=0.05)
QUICK_MODES = ModeSwitchTask(hold_min_s=0.2, hold_max_s=0.4)
SINGLE_CASES = [
    ("CiliaWalker1D-v0", {"nudges": True, "observe_cilia": True, "task": QUICK_SHUTTLE}),
    ("CiliaWalker1D-v0", {"task": CountingTask(), "vibration": SubclassedMap.bidirectional()}),
    ("CiliaWalker2D-v0", {"nudges": True, "observe_cilia": True, "task": QUICK_MODES}),
    ("CiliaWalker2D-v0", {"task": "none", "init": "vortex"}),
    ("CiliaSingleCilium-v0", {"task": ShuttleTask(reach=0.01, dwell_s=0.05)}),
    ("CiliaSingleCilium-v0", {"task": "none", "init": "aligned"}),
]


def assert_same(a, b, where="record"):
    """Exact equality of nested records (arrays, dicts, tuples, lists, scalars)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)) and not isinstance(a, np.ndarray):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert_same(list(a), list(b), where)
    else:
        np.testing.assert_array_equal(a, b, err_msg=where, strict=True)


def _copy(x):
    return pickle.loads(pickle.dumps(x))


def run_vector(env, actions):
    return [_copy(env.step(a)) for a in actions]


def run_swarm(env, actions):
    record = []
    for a in actions:
        if not env.agents:
            record.append(_copy(env.reset()))
        record.append(_copy(env.step(dict(zip(env.possible_agents, a, strict=True)))))
        record.append(_copy(env.state()))
    return record


def check_replay(make, reset, run, actions, k):
    """Run k steps, save, run the rest; replay it from the state here, in a fresh env, pickled."""
    env = make()
    reset(env)
    run(env, actions[:k])
    saved = env.get_state()
    original = run(env, actions[k:])
    env.set_state(saved)
    assert_same(original, run(env, actions[k:]), "same env")
    env.set_state(saved)  # a state is not used up: a second branch replays too
    assert_same(original, run(env, actions[k:]), "second branch")
    fresh = make()
    fresh.set_state(pickle.loads(pickle.dumps(saved)))
    assert_same(original, run(fresh, actions[k:]), "fresh env, pickled state")
    return saved


@pytest.mark.parametrize(("env_id", "kwargs"), SINGLE_CASES)
def test_single_env_replays_from_a_state(env_id, kwargs):
    def make():
        return gym.make(env_id, **copy.deepcopy(kwargs)).unwrapped

    n_actions = make().action_space.shape[0]
    actions = np.random.default_rng(1).uniform(-1.2, 1.2, (24, n_actions)).astype(np.float32)

    def run(env, acts):  # the unwrapped env has no TimeLimit: reset every 12 steps here
        record = []
        for a in acts:
            record.append(_copy(env.step(a)))
            if env.core.steps[0] >= 12:
                record.append(_copy(env.reset()))
        return record

    saved = check_replay(make, lambda e: e.reset(seed=4), run, actions, k=7)
    assert saved.version == STATE_VERSION
    assert (saved.env_id, saved.kind, saved.num_envs) == (env_id, "env", 1)


def test_cilium_state_keeps_the_mode_window():
    """Saved as the cilium slows down: the switch to STATIC reads the saved window."""

    def make():
        return gym.make("CiliaSingleCilium-v0", task="none").unwrapped

    actions = np.array([[0.0]] * 30 + [[-1.0]] * 22, np.float32)  # Gamma 3, then 0

    def run(env, acts):
        return [_copy(env.step(a)) for a in acts]

    check_replay(make, lambda e: e.reset(seed=4), run, actions, k=36)
    env = make()
    env.reset(seed=4)
    modes = [out[4]["mode"] for out in run(env, actions)]
    assert modes[35] == Mode.TRANSLATION
    assert modes[-1] == Mode.STATIC  # the switch happens inside the replayed part


def test_state_keeps_the_noise_stream():
    """The noise generators are saved: the continuation differs from one with other noise rows."""
    env = gym.make("CiliaWalker2D-v0").unwrapped
    env.reset(seed=0)
    action = np.ones(1, np.float32)
    saved = env.get_state()
    a = run_vector_like(env, action)
    env.set_state(saved)
    env.core.state.rng[:] = np.random.default_rng(9).integers(1, 2**63, (1, 4), dtype=np.uint64)
    b = run_vector_like(env, action)
    env.set_state(saved)
    assert not np.array_equal(a, b)
    np.testing.assert_array_equal(a, run_vector_like(env, action))


def run_vector_like(env, action, n=10):
    return np.array([env.step(action)[0] for _ in range(n)])


@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
@pytest.mark.parametrize("autoreset", ["NextStep", "SameStep"])
def test_vector_env_replays_across_autoresets(env_id, autoreset):
    """4 sub-envs (the walkers' multi-threaded path), episodes of 3 steps, saved mid-episode."""
    kwargs = {"task": QUICK_MODES} if env_id == "CiliaWalker2D-v0" else {}

    def make():
        return gym.make_vec(
            env_id,
            num_envs=4,
            vectorization_mode="vector_entry_point",
            max_episode_steps=3,
            autoreset_mode=autoreset,
            **kwargs,
        )

    actions = np.random.default_rng(2).uniform(-1, 1, (10, 4, 1)).astype(np.float32)
    saved = check_replay(make, lambda e: e.reset(seed=[3, None, 5, 6]), run_vector, actions, k=5)
    assert saved.kind == "vector"
    assert saved.num_envs == 4


def test_vector_env_state_saved_on_the_autoreset_step():
    """Saved just as sub-envs finished: the next step's pending resets are part of the state."""

    def make():
        return gym.make_vec(
            "CiliaWalker1D-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            max_episode_steps=3,
        )

    actions = np.random.default_rng(3).uniform(-1, 1, (8, 2, 1)).astype(np.float32)
    check_replay(make, lambda e: e.reset(seed=0), run_vector, actions, k=3)


@pytest.mark.parametrize("kwargs", [{"nudges": True, "max_cycles": 4}, {"shared_plate": True}])
def test_swarm_replays_from_a_state(kwargs):
    def make():
        return swarm_v0.parallel_env(n_walkers=2, **kwargs)

    n_actions = make().action_space("walker_0").shape[0]
    actions = np.random.default_rng(4).uniform(-1, 1, (9, 2, n_actions)).astype(np.float32)
    saved = check_replay(make, lambda e: e.reset(seed=8), run_swarm, actions, k=3)
    assert (saved.env_id, saved.kind) == ("swarm_v0", "swarm")


def test_state_of_a_fresh_env_restores_a_fresh_env():
    env = gym.make("CiliaWalker1D-v0").unwrapped
    before = env.get_state()
    env.reset(seed=1)
    env.step(np.ones(1, np.float32))
    env.set_state(before)
    new = gym.make("CiliaWalker1D-v0").unwrapped
    assert_same(new.reset(seed=2), env.reset(seed=2))
    assert_same(new.step(np.ones(1, np.float32)), env.step(np.ones(1, np.float32)))


@pytest.mark.parametrize(
    ("target", "change", "match"),
    [
        ("CiliaWalker2D-v0", {}, "from 'CiliaWalker1D-v0' \\(env\\), not from 'CiliaWalker2D-v0'"),
        ("CiliaWalker1D-v0", {"version": STATE_VERSION + 1}, "version"),
        ("CiliaWalker1D-v0", {"env_id": "CiliaWalker1D-v1"}, "CiliaWalker1D-v1"),
        ("CiliaWalker1D-v0", {"kind": "vector"}, "\\(vector\\)"),
        ("CiliaWalker1D-v0", {"num_envs": 2}, "2 sub-envs"),
    ],
)
def test_a_state_from_elsewhere_is_rejected(target, change, match):
    source = gym.make("CiliaWalker1D-v0").unwrapped
    source.reset(seed=0)
    saved = dataclasses.replace(source.get_state(), **change)
    env = gym.make(target).unwrapped
    env.reset(seed=0)
    before = env.get_state()
    with pytest.raises(ValueError, match=match):
        env.set_state(saved)
    assert_same(before.arrays, env.get_state().arrays, "nothing written")


def test_rejects_other_arguments_shapes_and_objects():
    env = gym.make("CiliaWalker2D-v0").unwrapped
    saved = env.get_state()
    with pytest.raises(ValueError, match=r"gamma_max: 6.0 \(state\) vs 5.0 \(env\)"):
        gym.make("CiliaWalker2D-v0", gamma_max=5.0).unwrapped.set_state(saved)
    with pytest.raises(ValueError, match=r"core\.trail .*render_mode"):
        gym.make("CiliaWalker2D-v0", render_mode="rgb_array").unwrapped.set_state(saved)
    vec = gym.make_vec("CiliaWalker2D-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match=r"\(env\), not from 'CiliaWalker2D-v0' \(vector\)"):
        vec.set_state(saved)
    with pytest.raises(ValueError, match="state has 2 sub-envs, this env 3"):
        gym.make_vec(
            "CiliaWalker2D-v0", num_envs=3, vectorization_mode="vector_entry_point"
        ).set_state(vec.get_state())
    with pytest.raises(ValueError, match="must be an EnvState"):
        env.set_state({"version": STATE_VERSION})
    with pytest.raises(ValueError, match=r"from 'CiliaWalker2D-v0' \(env\), not from 'swarm_v0'"):
        swarm_v0.parallel_env(n_walkers=1).set_state(saved)


def test_state_is_a_frozen_copy():
    env = gym.make("CiliaWalker2D-v0").unwrapped
    env.reset(seed=0)
    saved = env.get_state()
    y = saved.arrays["core.state.y"].copy()
    env.step(np.ones(1, np.float32))
    np.testing.assert_array_equal(saved.arrays["core.state.y"], y)
    assert isinstance(saved, EnvState)
    with pytest.raises(dataclasses.FrozenInstanceError):
        saved.version = 0


def test_docs_examples_run():
    """The code blocks of docs/saving.md run as written, in order, in one namespace."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "saving.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 2
    namespace = {}
    for block in blocks:
        exec(textwrap.dedent(block), namespace)
    assert namespace["saved"][1] == 1  # the second block's step count


def test_wrapped_env_with_its_step_count_truncates_where_the_original_does():
    env = gym.make("CiliaWalker1D-v0", max_episode_steps=10)
    env.reset(seed=0)
    action = np.zeros(1, np.float32)
    for _ in range(4):
        env.step(action)
    saved = env.unwrapped.get_state(), env.get_wrapper_attr("_elapsed_steps")
    other = gym.make("CiliaWalker1D-v0", max_episode_steps=10)
    other.reset()
    other.unwrapped.set_state(saved[0])
    other.set_wrapper_attr("_elapsed_steps", saved[1])
    record = [[_copy(e.step(action)) for _ in range(6)] for e in (env, other)]
    assert_same(record[0], record[1])
    assert record[1][-1][3]  # truncated at step 10 of the episode


#: One env of every kind: each id of ``cilia_envs.ENV_IDS`` (single and native vector env, with
#: and without a render_mode and the mode observer) and ``swarm_v0``.
def _every_env():
    for env_id in cilia_envs.ENV_IDS:
        yield env_id, lambda i=env_id: gym.make(i).unwrapped
        yield f"{env_id} rgb_array", lambda i=env_id: gym.make(i, render_mode="rgb_array").unwrapped
        yield (
            f"{env_id} vector",
            lambda i=env_id: gym.make_vec(i, num_envs=2, vectorization_mode="vector_entry_point"),
        )
    yield (
        "walker 2D observe_mode",
        lambda: gym.make("CiliaWalker2D-v0", observe_mode=True).unwrapped,
    )
    yield (
        "walker 1D NumPy task",
        lambda: gym.make("CiliaWalker1D-v0", task=CountingTask()).unwrapped,
    )
    yield "swarm_v0", lambda: swarm_v0.parallel_env(n_walkers=2)
    yield "swarm_v0 passive", lambda: swarm_v0.parallel_env(n_walkers=2, task="none")


EVERY_ENV = dict(_every_env())


def declared(obj, path, out):
    """``path -> (owner, value)`` of ``obj``'s STATE_FIELDS, parts followed (as the state does)."""
    for name in type(obj).STATE_FIELDS:
        assert hasattr(obj, name), f"{type(obj).__qualname__} lists {name!r}, has no such field"
        value = getattr(obj, name)
        if hasattr(type(value), "STATE_FIELDS"):
            declared(value, f"{path}.{name}", out)
        else:
            out[f"{path}.{name}"] = (obj, value)
    return out


def is_generator_list(value):
    return isinstance(value, list) and all(isinstance(g, np.random.Generator) for g in value)


@pytest.mark.parametrize("case", list(EVERY_ENV))
def test_every_declared_field_is_state_of_a_saved_kind(case):
    """Each listed field exists and is an array, a generator (list), a part or a task's value.

    No listed array is a view of another listed one, the state's keys are exactly the
    env-level fields and the declared ones, and the constants the scan of version 1 saved are
    not among them.
    """
    env = EVERY_ENV[case]()
    env.reset(seed=0)
    fields = declared(env.core, "core", {})
    arrays = []
    for path, (owner, value) in fields.items():
        if isinstance(owner, Task):  # a task's fields: its state array or plain values
            assert not isinstance(value, (np.random.Generator, Task)), path
            continue
        if value is None:  # an optional part the env was made without (the mode observer)
            assert path.endswith(".mode_observer"), path
            continue
        ok = isinstance(value, (np.ndarray, np.random.Generator)) or is_generator_list(value)
        assert ok, f"{path} is a {type(value).__name__}"
        if isinstance(value, np.ndarray):
            arrays.append((path, value))
    for i, (path, a) in enumerate(arrays):
        for other, b in arrays[i + 1 :]:
            assert not np.shares_memory(a, b), f"{path} and {other} are one array"
    saved = env.get_state()
    env_fields = {k for k in saved.arrays.keys() | saved.values.keys() if k.startswith("env.")}
    assert saved.arrays.keys() | saved.values.keys() == env_fields | fields.keys()
    core_arrays = saved.arrays.keys() - env_fields
    assert {k for k, (_, v) in fields.items() if isinstance(v, np.ndarray)} == core_arrays
    assert all(k.split(".")[-1] not in ("_consts", "_obs_bounds", "_all") for k in saved.arrays)
    assert any(k.startswith(("core.state.", "core.swarm.state.")) for k in saved.arrays)


@pytest.mark.parametrize("case", ["CiliaWalker2D-v0", "CiliaSingleCilium-v0", "swarm_v0"])
def test_a_cache_on_a_core_does_not_change_the_state(case):
    """An attribute nobody listed (a cache on the core, its engine state, its task) is not saved."""
    env = EVERY_ENV[case]()
    env.reset(seed=1)
    before = env.get_state()
    core = env.core
    core._my_cache = np.zeros(3)
    core._my_generator = np.random.default_rng(0)
    object.__setattr__(core.state, "_my_cache", np.ones(2))  # the cilium's state is frozen
    object.__setattr__(core.task, "_my_counter", 3)  # a task nobody listed the counter of
    after = env.get_state()
    assert after.arrays.keys() == before.arrays.keys()
    assert after.values.keys() == before.values.keys()
    assert len(after.generators) == len(before.generators)
    env.set_state(before)  # the layouts match
    np.testing.assert_array_equal(core._my_cache, np.zeros(3))


@pytest.mark.parametrize("case", list(EVERY_ENV))
def test_a_state_round_trips_through_pickle(case):
    env = EVERY_ENV[case]()
    env.reset(seed=2)
    saved = env.get_state()
    again = pickle.loads(pickle.dumps(saved))
    assert isinstance(again, EnvState)
    assert dataclasses.asdict(again).keys() == dataclasses.asdict(saved).keys()
    for f in dataclasses.fields(EnvState):
        assert_same(getattr(saved, f.name), getattr(again, f.name), f.name)
    env.set_state(again)
    assert_same(saved.arrays, env.get_state().arrays)


EXTRA_CASES = [
    ("CiliaWalker2D-v0", {"observe_mode": True, "render_mode": "rgb_array", "decision_steps": 3}),
    ("CiliaWalker1D-v0", {"render_mode": "rgb_array", "nudges": True}),
    ("CiliaSingleCilium-v0", {"render_mode": "rgb_array", "decision_steps": 2}),
    ("CiliaSwarm-v0", {"render_mode": "rgb_array"}),
    ("CiliaSwarm-v0", {"decision_steps": 2, "hold_min_s": 0.2, "hold_max_s": 0.3}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), EXTRA_CASES)
def test_more_envs_replay_from_a_state(env_id, kwargs):
    """Trails, the mode observer, decisions of several intervals and the plate env replay."""
    test_single_env_replays_from_a_state(env_id, kwargs)


def test_a_state_of_other_task_parameters_is_rejected():
    """The task's parameters are configuration (not in the state): a mismatch is named."""
    source = gym.make("CiliaWalker1D-v0", task=ShuttleTask(reach=0.05)).unwrapped
    source.reset(seed=0)
    env = gym.make("CiliaWalker1D-v0", task=ShuttleTask(reach=0.5)).unwrapped
    with pytest.raises(ValueError, match=r"task: ShuttleTask\(reach=0.05, .*\(state\) vs "):
        env.set_state(source.get_state())
    same = gym.make("CiliaWalker1D-v0", task=ShuttleTask(reach=0.05)).unwrapped
    same.set_state(source.get_state())
    assert "state" not in source.get_state().config["task"]  # the state array is not a parameter
