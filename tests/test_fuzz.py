"""Property-based tests (hypothesis): the envs, swarm_v0 and ``cilia_envs.stats`` fuzzed.

Properties, each over random configurations, seeds, batch sizes and action sequences:

* a valid configuration never gives a non-finite (or out-of-bounds) observation, reward or
  statistic, at any actions the API accepts (extremes, far out of range, any real dtype);
* an invalid argument raises ``ValueError`` or ``TypeError`` whose message names it;
* an invalid action (NaN, inf, wrong shape, non-real dtype) raises naming the action and
  leaves the env as it was (its :meth:`get_state` is unchanged);
* sub-env b of a native vector env seeded s replays the single env seeded s + b step for step.

Profiles (``tests/conftest.py``): ``ci`` (default; the example counts of
:data:`EXAMPLES` scaled per test by cost) and ``slow`` (``--hypothesis-profile=slow``). The
numba kernels compile once per process (15-30 s cold, then cached on disk); an env is cheap
to make after that, so each example makes its own.
"""

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

import cilia_envs
from cilia_envs import swarm_v0
from cilia_envs.envs.tasks import ModeSwitchTask, ShuttleTask
from cilia_envs.stats import SceneConfig, scene_statistics

#: A valid gamma_max below the onset of motion (Gamma = 1) gives zero-width velocity bounds,
#: which Gymnasium's checker warns about.
pytestmark = pytest.mark.filterwarnings("ignore:.*maximum and minimum values are equal")
#: Examples per test in the loaded profile; costly properties run a fraction of them.
EXAMPLES = settings.default.max_examples
DESIGNS = ("square5", "square10", "bidirectional5", "ring16")
WALKER_IDS = ("CiliaWalker1D-v0", "CiliaWalker2D-v0")
BAD_NUMBERS = (0.0, -1.0, math.nan, math.inf, -math.inf, "1", None, True)


def scaled(fraction: float) -> settings:
    """Settings running ``fraction`` of the profile's examples (at least 3)."""
    return settings(
        max_examples=max(3, round(EXAMPLES * fraction)),
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def assert_names(error: Exception, name: str) -> None:
    """The message names the parameter (as written, or in prose: ``track length``)."""
    text = str(error)
    assert name in text or name.replace("_", " ") in text, (name, text)


# -- strategies ---------------------------------------------------------------------------------
def step_times(physics_dt: st.SearchStrategy[float], most: int) -> st.SearchStrategy[dict]:
    """``physics_dt`` and a ``control_dt`` of 1 to ``most`` of its steps."""
    return st.tuples(physics_dt, st.integers(1, most)).map(
        lambda t: {"physics_dt": t[0], "control_dt": t[0] * t[1]}
    )


@st.composite
def walker_kwargs(draw, env_id: str) -> dict:
    """Any valid CiliaWalker1D/2D-v0 configuration (within the stable steps of today's checks)."""
    kwargs = {
        "design": draw(st.sampled_from(DESIGNS)),
        "gamma_max": draw(st.floats(0.5, 8.0)),
        "nudges": draw(st.booleans()),
        "force_max": draw(st.floats(0.01, 1.0)),
        "torque_max": draw(st.floats(0.01, 2.0)),
        "observe_cilia": draw(st.booleans()),
        "gamma_cost": draw(st.floats(0.0, 1.0)),
        "nudge_cost": draw(st.floats(0.0, 1.0)),
        "init": draw(st.sampled_from(("random", "aligned", "vortex"))),
        "trail_length": draw(st.integers(0, 20)),
        **draw(step_times(st.sampled_from((0.0025, 0.005)), 40)),
    }
    quick = ShuttleTask(reach=0.05) if "1D" in env_id else ModeSwitchTask(0.1, 0.3)
    kwargs["task"] = draw(st.sampled_from(("default", "none", quick)))
    if "1D" in env_id:
        kwargs["track_length_cm"] = draw(st.floats(8.0, 40.0))
    else:
        kwargs["arena_radius_cm"] = draw(st.floats(5.0, 20.0))
    return kwargs


def cilium_kwargs() -> st.SearchStrategy[dict]:
    """Any valid CiliaSingleCilium-v0 configuration (whole half periods of 12.5 ms)."""
    return st.fixed_dictionaries(
        {
            "gamma_max": st.floats(0.5, 8.0),
            "control_dt": st.integers(1, 4).map(lambda k: 0.0125 * k),
            "task": st.sampled_from(("default", "shuttle", "none", ShuttleTask(0.02, 0.5, 0.05))),
            "gamma_cost": st.floats(0.0, 1.0),
            "init": st.sampled_from(("random", "aligned")),
            "trail_length": st.integers(0, 20),
        }
    )


@st.composite
def plate_kwargs(draw) -> dict:
    """Any valid CiliaSwarm-v0 configuration (a few walkers, to keep the examples cheap)."""
    return {
        "n_walkers": draw(st.integers(1, 4)),
        "design": draw(st.sampled_from(DESIGNS)),
        "gamma_max": draw(st.floats(0.5, 8.0)),
        "nudges": draw(st.booleans()),
        "force_max": draw(st.floats(0.01, 1.0)),
        "torque_max": draw(st.floats(0.01, 2.0)),
        "gamma_cost": draw(st.floats(0.0, 1.0)),
        "nudge_cost": draw(st.floats(0.0, 1.0)),
        "init": draw(st.sampled_from(("random", "aligned", "vortex"))),
        "trail_length": draw(st.integers(0, 20)),
        "task": draw(st.sampled_from(("spin_fraction", "none"))),
        "reward": draw(st.sampled_from(("band", "distance"))),
        "arena_radius_cm": draw(st.floats(10.0, 20.0)),
        **draw(step_times(st.sampled_from((0.0025, 0.005)), 40)),
    }


def env_kwargs(env_id: str) -> st.SearchStrategy[dict]:
    if env_id == "CiliaSingleCilium-v0":
        return cilium_kwargs()
    return plate_kwargs() if env_id == "CiliaSwarm-v0" else walker_kwargs(env_id)


REAL_DTYPES = (np.float32, np.float64, np.int64, np.int8, np.bool_, np.float16)


def actions(shape: tuple[int, ...], dtypes: tuple = REAL_DTYPES) -> st.SearchStrategy[np.ndarray]:
    """Actions the API accepts: uniform, extremes, far out of range, in any real dtype."""
    size = int(np.prod(shape))
    values = st.one_of(
        st.floats(-1.0, 1.0),
        st.sampled_from((-1.0, 0.0, 1.0)),
        st.floats(-1e30, 1e30),
        st.sampled_from((-1e300, 1e300, 5e-324)),
    )
    dtype = st.sampled_from(dtypes)

    def build(args):
        vals, dt = args
        arr = np.asarray(vals, np.float64).reshape(shape)
        # 1e300 in float32 is inf (rejected): clip to the dtype's range first, as a user would
        limit = np.finfo(dt).max if np.issubdtype(dt, np.floating) else 100
        return np.clip(arr, -limit, limit).astype(dt)

    return st.tuples(st.lists(values, min_size=size, max_size=size), dtype).map(build)


def bad_actions(shape: tuple[int, ...]) -> st.SearchStrategy:
    """Actions the API must reject: a non-finite entry, a wrong shape or a non-real dtype."""
    size = int(np.prod(shape))

    def with_nonfinite(args):
        index, value = args
        arr = np.zeros(shape, np.float32)
        arr.reshape(-1)[index % size] = value
        return arr

    nonfinite = st.tuples(st.integers(0, 99), st.sampled_from((math.nan, math.inf, -math.inf)))
    wrong_shape = st.sampled_from(((), (size + 1,), (1, *shape), (0,))).map(np.zeros)
    wrong_dtype = st.sampled_from(
        (
            np.full(shape, 0.5 + 0.5j),
            np.full(shape, "0.5"),
            np.full(shape, None, dtype=object),
        )
    )
    return st.one_of(nonfinite.map(with_nonfinite), wrong_shape, wrong_dtype)


def invalid_value(table: dict[str, tuple]) -> st.SearchStrategy[tuple[str, object]]:
    """``(name, value)``: one argument of ``table`` set to one of its invalid values."""
    return st.sampled_from(sorted(table)).flatmap(
        lambda name: st.tuples(st.just(name), st.sampled_from(table[name]))
    )


WALKER_INVALID = {
    **dict.fromkeys(
        ("gamma_max", "force_max", "torque_max", "control_dt", "physics_dt"), BAD_NUMBERS
    ),
    **dict.fromkeys(("gamma_cost", "nudge_cost"), (-0.1, math.nan, math.inf, "0", None)),
    **dict.fromkeys(("nudges", "observe_cilia"), (1, 0, "yes", None)),
    "init": ("sideways", 3, None),
    "trail_length": (-1, 2.5, "10", None),
    "design": ("square7", 5, None),
    "task": ("fly", 3, None),
    "vibration": ("isotropic", 3),
    "noize": (0.1,),
}
CILIUM_INVALID = {
    **dict.fromkeys(("gamma_max", "control_dt"), BAD_NUMBERS),
    "physics_dt": tuple(v for v in BAD_NUMBERS if v is not None),  # None: the env picks it
    "gamma_cost": (-0.1, math.nan, "0"),
    "init": ("vortex", 3, None),
    "params": (None, 3, "default"),
    "task": ("modes", 3),
    "trail_length": (-1, 2.5),
    "nudges": (True,),  # not an argument of the cilium
}
SCENE_SIZE_INVALID = {"track_length_cm": (0.5, 1e-9, math.inf), "arena_radius_cm": (1.0, 1e-9)}


# -- the Gymnasium envs -------------------------------------------------------------------------
def check_output(space: gym.spaces.Box, obs, reward, info) -> None:
    assert obs.dtype == np.float32
    assert np.all(np.isfinite(obs)), obs
    assert space.contains(obs), (obs, space)
    assert math.isfinite(reward), reward
    assert not info["diverged"]


@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
@given(data=st.data())
@scaled(1.0)
def test_valid_config_gives_finite_bounded_outputs(env_id, data):
    kwargs = data.draw(env_kwargs(env_id), label="kwargs")
    horizon = data.draw(st.integers(1, 4), label="max_episode_steps")
    try:
        env = gym.make(env_id, max_episode_steps=horizon, **kwargs)
    except ValueError as err:
        # the construction-time stability check rejects some corners of the drawn ranges
        # (a small arena's impact bound at a 5 ms step): those are not valid configurations
        if "would diverge" not in str(err):
            raise
        reject()
    obs, info = env.reset(seed=data.draw(st.integers(0, 2**32 - 1), label="seed"))
    check_output(env.observation_space, obs, 0.0, info)
    n_steps = 8 if env_id != "CiliaSingleCilium-v0" else 4
    sequence = data.draw(st.lists(actions(env.action_space.shape), min_size=1, max_size=n_steps))
    for action in sequence:
        obs, reward, terminated, truncated, info = env.step(action)
        check_output(env.observation_space, obs, reward, info)
        assert not terminated  # only a divergence terminates
        if truncated:
            obs, info = env.reset()
            check_output(env.observation_space, obs, 0.0, info)


@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
@given(data=st.data())
@scaled(1.0)
def test_invalid_argument_is_named(env_id, data):
    table = CILIUM_INVALID if env_id == "CiliaSingleCilium-v0" else WALKER_INVALID
    if env_id != "CiliaSingleCilium-v0":
        key = "track_length_cm" if "1D" in env_id else "arena_radius_cm"
        table = {**table, key: (*BAD_NUMBERS, *SCENE_SIZE_INVALID[key])}
    name, value = data.draw(invalid_value(table), label="argument")
    with pytest.raises((ValueError, TypeError)) as err:
        gym.make(env_id, **{name: value})
    assert_names(err.value, name)


def test_control_dt_not_a_multiple_of_the_step_is_named():
    with pytest.raises(ValueError, match="control_dt must be a positive whole multiple"):
        gym.make("CiliaWalker2D-v0", control_dt=0.1, physics_dt=0.03)
    with pytest.raises(ValueError, match="half plate period"):
        gym.make("CiliaSingleCilium-v0", control_dt=0.02)


@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
@given(data=st.data())
@scaled(1.0)
def test_invalid_action_is_named_and_changes_nothing(env_id, data):
    nudges = {"nudges": data.draw(st.booleans())} if env_id in WALKER_IDS else {}
    env = gym.make(env_id, **nudges).unwrapped
    env.reset(seed=data.draw(st.integers(0, 2**16), label="seed"))
    env.step(np.zeros(env.action_space.shape, np.float32))
    before = env.get_state()
    bad = data.draw(bad_actions(env.action_space.shape), label="action")
    with pytest.raises((ValueError, TypeError)) as err:
        env.step(bad)
    assert_names(err.value, "action")
    after = env.get_state()
    for key, arr in before.arrays.items():
        np.testing.assert_array_equal(arr, after.arrays[key], err_msg=key)
    assert before.generators == after.generators


@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
@given(data=st.data())
@scaled(0.5)
def test_vector_env_equals_the_single_envs(env_id, data):
    n_envs = data.draw(st.integers(1, 5), label="num_envs")  # >= 4: the multi-threaded kernel
    seed = data.draw(st.integers(0, 2**31), label="seed")
    horizon = data.draw(st.integers(1, 4), label="max_episode_steps")
    kwargs = {"nudges": data.draw(st.booleans())} if env_id in WALKER_IDS else {}
    vec = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        max_episode_steps=horizon,
        autoreset_mode="SameStep",
        **kwargs,
    )
    shape = vec.action_space.shape
    n_steps = data.draw(st.integers(1, 6 if env_id != "CiliaSingleCilium-v0" else 3))
    sequence = [data.draw(actions(shape, (np.float32,))) for _ in range(n_steps)]
    v_obs, _ = vec.reset(seed=seed)
    record = [vec.step(a) for a in sequence]
    single = gym.make(env_id, max_episode_steps=horizon, **kwargs)
    for b in range(n_envs):
        obs, _ = single.reset(seed=seed + b)
        np.testing.assert_array_equal(obs, v_obs[b])
        for a, (o, r, te, tr, info) in zip(sequence, record, strict=True):
            obs, reward, terminated, truncated, _ = single.step(a[b])
            assert (reward, terminated, truncated) == (r[b], te[b], tr[b])
            if terminated or truncated:
                np.testing.assert_array_equal(obs, info["final_obs"][b])
                obs, _ = single.reset()
            np.testing.assert_array_equal(obs, o[b])


# -- swarm_v0 -----------------------------------------------------------------------------------
SWARM_INVALID = {
    **dict.fromkeys(
        ("gamma_max", "force_max", "torque_max", "control_dt", "physics_dt", "arena_radius_cm"),
        BAD_NUMBERS,
    ),
    **dict.fromkeys(("gamma_cost", "nudge_cost"), (-0.1, math.nan, "0", None)),
    **dict.fromkeys(("n_walkers", "max_cycles"), (0, -1, 1.5, "2", None, True)),
    **dict.fromkeys(("k_neighbors", "trail_length"), (-1, 1.5, "2", None)),
    **dict.fromkeys(("shared_plate", "nudges"), (1, "yes", None)),
    "task": ("modes", 3),
    "init": ("sideways", None),
    "design": ("square7", 5),
    "vibration": ("isotropic", 3),
    "noize": (0.1,),
}


def swarm_kwargs() -> st.SearchStrategy[dict]:
    """Any valid swarm: up to 4 walkers in arenas where they fit, 0.5-1 ms steps."""
    return st.tuples(
        st.fixed_dictionaries(
            {
                "n_walkers": st.integers(1, 4),
                "design": st.sampled_from(("square5", "square10")),
                "arena_radius_cm": st.floats(18.0, 25.0),
                "gamma_max": st.floats(0.5, 6.0),
                "shared_plate": st.booleans(),
                "nudges": st.booleans(),
                "force_max": st.floats(0.01, 1.0),
                "torque_max": st.floats(0.01, 2.0),
                "k_neighbors": st.integers(0, 4),
                "task": st.sampled_from(("mode", "none")),
                "gamma_cost": st.floats(0.0, 1.0),
                "init": st.sampled_from(("random", "aligned", "vortex")),
                "max_cycles": st.integers(1, 4),
                "trail_length": st.integers(1, 10),  # 0: test_swarm_without_trail_runs
            }
        ),
        step_times(st.sampled_from((0.0005, 0.001)), 100),
    ).map(lambda t: {**t[0], **t[1]})


@given(data=st.data())
@scaled(0.5)
def test_swarm_valid_config_gives_finite_bounded_outputs(data):
    env = swarm_v0.parallel_env(**data.draw(swarm_kwargs(), label="kwargs"))
    space = env.observation_space("walker_0")
    obs, _ = env.reset(seed=data.draw(st.integers(0, 2**32 - 1), label="seed"))
    shape = env.action_space("walker_0").shape
    for _ in range(data.draw(st.integers(1, 6), label="steps")):
        if not env.agents:
            obs, _ = env.reset()
        acts = {a: data.draw(actions(shape)) for a in env.agents}
        obs, rewards, terminations, _, infos = env.step(acts)
        for agent in env.possible_agents:
            assert np.all(np.isfinite(obs[agent]))
            assert space.contains(obs[agent])
            assert not infos[agent]["diverged"]
        assert all(math.isfinite(r) for r in rewards.values())
        assert not any(terminations.values())
        assert env.state_space.contains(env.state())


@given(data=st.data())
@scaled(1.0)
def test_swarm_invalid_argument_is_named(data):
    name, value = data.draw(invalid_value(SWARM_INVALID), label="argument")
    with pytest.raises((ValueError, TypeError)) as err:
        swarm_v0.parallel_env(**{name: value})
    assert_names(err.value, name)


@given(data=st.data())
@scaled(0.5)
def test_swarm_non_finite_or_misshapen_action_is_named(data):
    env = swarm_v0.parallel_env(n_walkers=2, physics_dt=0.0025)  # inside the pair bound
    env.reset(seed=0)
    shape = env.action_space("walker_0").shape
    bad = data.draw(bad_actions(shape).filter(lambda a: a.dtype.kind in "biuf"), label="action")
    agent = data.draw(st.sampled_from(env.possible_agents), label="agent")
    acts = {a: np.zeros(shape, np.float32) for a in env.agents} | {agent: bad}
    with pytest.raises(ValueError, match=f"action of {agent}"):
        env.step(acts)


@pytest.mark.parametrize("bad", [np.full(1, 0.5 + 0.5j), np.full(1, "0.5")])
def test_swarm_non_real_action_is_named(bad):
    """Found by the fuzzing: complex lost its imaginary part, a string was not named."""
    env = swarm_v0.parallel_env(n_walkers=1, physics_dt=0.005)
    env.reset(seed=0)
    with pytest.raises((ValueError, TypeError), match="action of walker_0"):
        env.step({"walker_0": bad})


def test_swarm_without_trail_runs():
    """Found by the fuzzing: a trail of length 0 raised IndexError (now the shared ring buffer)."""
    env = swarm_v0.parallel_env(
        n_walkers=1, trail_length=0, physics_dt=0.005, render_mode="rgb_array"
    )
    env.reset(seed=0)
    obs, *_ = env.step({"walker_0": np.zeros(1, np.float32)})
    assert np.all(np.isfinite(obs["walker_0"]))
    assert env.render().ndim == 3


# -- cilia_envs.stats ---------------------------------------------------------------------------
def scene_options() -> st.SearchStrategy[dict]:
    """Short valid scenes of every kind, at the paper's steps (dt <= 0.01) and below."""
    return st.fixed_dictionaries(
        {
            "scene": st.sampled_from(("track", "track-bidirectional", "arena")),
            "design": st.sampled_from(DESIGNS),
            "inertia": st.floats(0.2, 5.0),
            "noise": st.floats(0.0, 0.5),
            "tau_n": st.floats(0.2, 2.0),
            "dt": st.sampled_from((0.005, 0.01)),
            "scheme": st.sampled_from(("euler", "heun")),
            "duration": st.floats(1.0, 20.0),
            "transient": st.floats(0.0, 5.0),
            "seed": st.integers(0, 2**32 - 1),
            "init": st.sampled_from(("random", "aligned", "vortex")),
            "track_length": st.floats(15.0, 60.0),
            "arena_radius": st.floats(12.0, 40.0),
            "systems": st.integers(1, 2),
            "sample_every": st.sampled_from((0.01, 0.1, 0.5)),
            "min_dwell": st.floats(0.0, 2.0),
            "trapped_threshold": st.floats(0.01, 0.5),
        }
    )


def all_numbers(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from all_numbers(v)
    elif isinstance(value, (list, tuple)):
        for v in value:
            yield from all_numbers(v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield value


@given(options=scene_options())
@scaled(0.5)
def test_stats_valid_scene_gives_finite_statistics(options):
    out = scene_statistics(**options)
    numbers = list(all_numbers({k: v for k, v in out.items() if k != "config"}))
    assert numbers
    assert all(math.isfinite(x) for x in numbers), out
    assert math.isclose(sum(v for k, v in out["mode_fractions"].items() if k != "rotation"), 1.0)
    config = SceneConfig(**options)
    steps = round(config.transient / config.dt) + round(config.duration / config.dt)
    assert out["integration_steps"] == steps * config.rows


STATS_INVALID = {
    **dict.fromkeys(
        ("duration", "sample_every", "trapped_threshold"), (0.0, -1.0, math.nan, math.inf)
    ),
    **dict.fromkeys(("transient", "min_dwell"), (-1.0, math.nan, math.inf)),
    **dict.fromkeys(("inertia", "noise"), (-1.0, math.nan, math.inf)),
    "tau_n": (0.0, -1.0, math.nan),
    "dt": (0.0, -0.01, math.nan, math.inf),
    "scene": ("moon",),
    "init": ("sideways",),
    "scheme": ("rk9",),
    "design": ("square7",),
    "systems": (0, -1, 1.5),
    "walkers": (0, 1.5),
    "n_pinned": (1, -1, 2.5),
    "wall_force": ("push",),
    "wca_form": ("lj",),
    "seed": (-1, 1.5, "0"),
    "track_length": (1.0, -1.0),
    "arena_radius": (1.0, -1.0),
    "noize": (0.1,),
}


@given(argument=invalid_value(STATS_INVALID))
@scaled(1.0)
def test_stats_invalid_option_is_named(argument):
    name, value = argument
    scene = {"scene": "track"} if name == "track_length" else {}
    with pytest.raises((ValueError, TypeError)) as err:
        scene_statistics(**{"duration": 1.0, **scene, name: value})
    assert_names(err.value, name)


def test_stats_walkers_off_the_arena_are_named():
    with pytest.raises(ValueError, match="walkers > 1 needs scene 'arena'"):
        scene_statistics(scene="track", walkers=2, duration=1.0)


# -- what the fuzzing found, pinned ----------------------------------------------------------------
@pytest.mark.parametrize("env_id", cilia_envs.ENV_IDS)
@pytest.mark.parametrize("bad", [0.5 + 0.5j, "0.5", None], ids=["complex", "str", "object"])
def test_non_real_action_is_a_type_error(env_id, bad):
    env = gym.make(env_id)
    env.reset(seed=0)
    with pytest.raises(TypeError, match="action must be real numbers, got dtype"):
        env.step(np.full(1, bad))
    vec = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    with pytest.raises(TypeError, match="action must be real numbers"):
        vec.step(np.full((2, 1), bad))


@pytest.mark.parametrize(
    ("env_id", "name", "value", "match"),
    [
        ("CiliaWalker1D-v0", "track_length_cm", math.inf, "must be a finite number > 0"),
        ("CiliaWalker1D-v0", "track_length_cm", 1.0, "track_length_cm = 1.0 is too small"),
        ("CiliaWalker2D-v0", "arena_radius_cm", math.inf, "must be a finite number > 0"),
        ("CiliaWalker2D-v0", "arena_radius_cm", 1.0, "arena_radius_cm = 1.0 is too small"),
    ],
)
def test_scene_size_errors_name_the_argument(env_id, name, value, match):
    with pytest.raises(ValueError, match=match) as err:
        gym.make(env_id, **{name: value})
    assert_names(err.value, name)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"dt": 0.0}, "dt must be a finite number > 0, got"),
        ({"dt": math.nan}, "dt must be a finite number > 0, got"),
        ({"dt": -0.01}, "dt must be a finite number > 0, got"),
        ({"seed": -1}, "seed must be an integer >= 0"),
        ({"seed": 1.5}, "seed must be an integer >= 0"),
    ],
)
def test_stats_checks_dt_and_seed_first(options, match):
    with pytest.raises(ValueError, match=match):
        SceneConfig(**options)
