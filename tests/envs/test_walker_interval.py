"""The compiled env step against an independent NumPy replay through the engine's public API.

The replay advances a copy of the env's engine state with :meth:`ActiveSolid.advance` (the
controls from the map's public ``controls``), classifies the whole velocity series with
:func:`classify_2d` / :func:`classify_1d`, and rebuilds observations and rewards from the
env docstrings' formulas; the env must agree bit for bit (rewards to rounding).
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest

import cilia_envs  # noqa: F401 (registers the envs)
from cilia_envs.analysis.modes import (
    MODE_ENTER,
    MODE_LEAVE,
    MODE_SCALE_FLOOR,
    Mode,
    classify_1d,
    classify_2d,
)
from cilia_envs.envs.task_rules import COMMANDABLE_MODES
from cilia_envs.envs.tasks import (
    ModeSwitchTask,
    Motion,
    MotionSwitchTask,
    ShuttleTask,
)
from cilia_envs.envs.walker_interval import CONSTANTS, make_constants
from cilia_envs.physics.vibration import VibrationMap
from tests.envs.record_replay import NumpyShuttle, WrappedMap


def numpy_controls(m: VibrationMap, gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The map's docstring formulas in NumPy (independent of the compiled power law)."""
    u = np.maximum(0.0, (gamma - m.gamma_onset) / (m.gamma_ref - m.gamma_onset))
    a = u**m.speed_exponent
    d = np.where(u > 0, np.minimum(m.noise * u**m.noise_exponent, m.noise_max), 0.0)
    return a, a * d


def replay(env_id: str, n_steps: int, seed: int, **kwargs):
    """Run the env on random actions beside the NumPy replay; return both sides' series."""
    env = gym.make(env_id, **kwargs).unwrapped
    obs, info = env.reset(seed=seed)
    core = env.core
    state = core.state.copy()
    solid, cfg, dim = core.solid, core.config, core.dim
    rng = np.random.default_rng(seed + 1)
    span = cfg.n_substeps * core.dt
    got, want = [], []
    series, actions = [], []
    for _ in range(n_steps):
        action = rng.uniform(-1.3, 1.3, env.action_space.shape).astype(np.float32)
        actions.append(action)
        a = np.clip(action.astype(np.float64), -1, 1)
        gamma = cfg.gamma_max * 0.5 * (a[0] + 1.0)
        drive, noise = core.maps[0].controls(np.array([gamma]))
        force = cfg.force_max * a[1 : 1 + dim] if cfg.nudges else np.zeros(dim)
        torque = cfg.torque_max * core.design.inertia * a[3] if cfg.nudges and dim == 2 else 0.0
        before = state.y[0, : 3 if dim == 2 else 1].copy()
        rec = solid.advance(
            state,
            cfg.n_substeps,
            drive=drive,
            noise=noise,
            force=force[None],
            torque=torque,
            record_every=cfg.n_substeps,
            on_divergence="flag",
        )
        velocity = (state.y[0, : 3 if dim == 2 else 1] - before) / span
        series.append((velocity, drive[0]))
        obs, reward, term, _, info = env.step(action)
        got.append((obs, reward, info, core.state.y.copy()))
        want.append((state.y.copy(), velocity, gamma, bool(rec.contact[0, -1])))
        assert not term
    env.close()
    env.actions = actions
    return env, got, want, series


def command_one_hot(info: dict, missing_s: float = 0.0, cap_s: float = 30.0) -> np.ndarray:
    """The task inputs the env docstring gives for either mode task."""
    if "commanded_motion" in info:
        one_hot = np.zeros(len(Motion) + 1, np.float32)
        one_hot[Motion(info["commanded_motion"])] = 1.0
        one_hot[-1] = min(missing_s, cap_s) / cap_s
    else:
        one_hot = np.zeros(3, np.float32)
        one_hot[COMMANDABLE_MODES.index(info["commanded_mode"])] = 1.0
    return one_hot


def commanded_indicator(mode: int, info: dict, driven: bool = True) -> float:
    """The mode tasks' reward before costs, from the docstrings (not :func:`motion_matches`).

    A mode counts only over an interval the plate drove (``drive > 0``).
    """
    if not driven:
        return 0.0
    if "commanded_motion" not in info:
        return float(mode == info["commanded_mode"])
    if info["commanded_motion"] == Motion.SPIN:
        return float(mode in (Mode.ROTATION_CW, Mode.ROTATION_CCW))
    return float(mode == Mode.TRANSLATION)


def mode_block(modes, series, gammas, actions, task: str, control_dt: float) -> list[np.ndarray]:
    """The mode observer's entries after each step, from its docstring (a slow loop)."""
    classes = {
        "modes": lambda m: {1: 1, 2: 2, 3: 2}.get(int(m), 0),
        "modes_handed": lambda m: {1: 1, 2: 2, 3: 3}.get(int(m), 0),
    }[task]
    n_classes = 3 if task == "modes" else 4
    alphas = [1.0 - np.exp(-control_dt / tau) for tau in (1.0, 5.0)]
    held, last, averages, out = 0.0, -1, np.zeros(4), []
    for m, (v, _), gamma, action in zip(modes, series, gammas, actions, strict=True):
        c = classes(m)
        held = held + control_dt if c == last else control_dt
        last = c
        speed, omega = np.hypot(v[0], v[1]), v[2]
        for j, alpha in enumerate(alphas):
            averages[j] += alpha * (speed - averages[j])
            averages[2 + j] += alpha * (omega - averages[2 + j])
        one_hot = np.eye(n_classes)[c]
        applied = [gamma / 6.0, *np.clip(action[1:], -1, 1)]
        out.append(np.concatenate([one_hot, [min(held, 30.0) / 30.0], applied, averages]))
    return out


@pytest.mark.parametrize(
    ("nudges", "task"),
    [(False, "modes"), (True, "modes"), (False, "modes_handed"), (True, "modes_handed")],
)
def test_2d_step_equals_the_numpy_replay(nudges, task):
    env, got, want, series = replay("CiliaWalker2D-v0", 120, 4, nudges=nudges, task=task)
    core = env.core
    v_ref = np.array([max(d, MODE_SCALE_FLOOR) for _, d in series])
    vel = np.array([v for v, _ in series])
    modes = classify_2d(
        np.hypot(vel[:, 0], vel[:, 1]) / v_ref,
        vel[:, 2] / (v_ref * core.rotation_rates[0]),
        1.0,
        1.0,
        enter=MODE_ENTER,
        leave=MODE_LEAVE,
    )
    radius = core.boundary.radius
    gammas = [g for _, _, g, _ in want]
    blocks = mode_block(modes, series, gammas, env.actions, task, core.config.control_dt)
    missing_s = 0.0  # the missing clock; the replay is shorter than any hold time
    assert len({(i.get("commanded_motion"), i.get("commanded_mode")) for _, _, i, _ in got}) == 1
    for k, ((obs, _, info, y), (y_ref, v, gamma, contact)) in enumerate(
        zip(got, want, strict=True)
    ):
        met = commanded_indicator(modes[k], info, series[k][1] > 0) > 0
        missing_s = 0.0 if met else missing_s + core.config.control_dt
        np.testing.assert_array_equal(y, y_ref)
        assert info["gamma"] == gamma
        assert info["wall_contact"] == contact
        assert info["mode"] == modes[k]
        phi = y_ref[0, 2]
        pose = [y_ref[0, 0] / radius, y_ref[0, 1] / radius, np.cos(phi), np.sin(phi), *v]
        np.testing.assert_allclose(obs[:7], np.float32(pose), rtol=1e-6, atol=1e-7)
        task_obs = command_one_hot(info, missing_s)
        np.testing.assert_allclose(obs[7 : 7 + task_obs.size], task_obs, atol=1e-6)
        np.testing.assert_allclose(
            obs[7 + task_obs.size :], blocks[k], rtol=2e-6, atol=1e-6, err_msg=f"step {k}"
        )
    assert len({int(m) for m in modes}) >= 2  # the replay saw more than one mode
    assert not all(s[1] > 0 for s in series)  # and undriven intervals (Gamma below onset)


@pytest.mark.parametrize("task_class", [MotionSwitchTask, ModeSwitchTask])
def test_2d_reward_is_the_mode_indicator_minus_the_costs(task_class):
    task = task_class(hold_min_s=5.0, hold_max_s=5.0)  # several command changes
    env = gym.make("CiliaWalker2D-v0", nudges=True, task=task).unwrapped
    _, info = env.reset(seed=1)
    rng = np.random.default_rng(0)
    cfg = env.core.config
    hits = []
    for _ in range(200):
        action = rng.uniform(-1, 1, 4)
        previous = info  # the command in force during the interval
        _, reward, _, _, info = env.step(action)
        cost = cfg.gamma_cost * info["gamma"] / cfg.gamma_max + cfg.nudge_cost * np.mean(
            action[1:] ** 2
        )
        hit = commanded_indicator(info["mode"], previous, info["driven"])
        assert reward == pytest.approx(hit - cost, abs=1e-12)
        hits.append(hit)
    assert 0 < sum(hits) < len(hits)  # both outcomes were checked


def test_1d_shuttle_step_equals_the_numpy_replay():
    env, got, want, series = replay("CiliaWalker1D-v0", 150, 2, nudges=True)
    core = env.core
    v_ref = np.array([max(d, MODE_SCALE_FLOOR) for _, d in series])
    vel = np.array([v[0] for v, _ in series])
    moving = classify_1d(vel / v_ref, 1.0, enter=MODE_ENTER, leave=MODE_LEAVE) == Mode.TRANSLATION
    half = 0.5 * core.boundary.length
    for k, ((obs, _, info, y), (y_ref, v, gamma, _)) in enumerate(zip(got, want, strict=True)):
        np.testing.assert_array_equal(y, y_ref)
        assert info["gamma"] == gamma
        assert (info["mode"] == Mode.TRANSLATION) == moving[k]
        if not moving[k]:
            near = abs(y_ref[0, 0]) >= core.near_wall_distance and series[k][1] > 0
            assert info["mode"] == (Mode.TRAPPED if near else Mode.STATIC)
        np.testing.assert_allclose(obs[:2], np.float32([y_ref[0, 0] / half, v[0]]), rtol=1e-6)
        assert obs[2] == info["target_end"]


def test_numpy_task_and_map_give_the_compiled_trajectory():
    """A NumPy task and map run around the compiled calls and reproduce the compiled path."""
    kwargs = {"nudges": True}
    fast = gym.make("CiliaWalker1D-v0", task=ShuttleTask(), **kwargs)
    slow = gym.make(
        "CiliaWalker1D-v0",
        task=NumpyShuttle(),
        **kwargs,
        vibration=WrappedMap(VibrationMap.bidirectional()),
    )
    assert not slow.unwrapped.core._bound.vibration_table
    assert slow.unwrapped.core._python_task
    o1, _ = fast.reset(seed=3)
    o2, _ = slow.reset(seed=3)
    rng = np.random.default_rng(5)
    for _ in range(300):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        o1, r1, *_, i1 = fast.step(a)
        o2, r2, *_, i2 = slow.step(a)
        np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-7)
        assert r1 == pytest.approx(r2, abs=1e-12)
        assert i1["mode"] == i2["mode"]
        assert i1["target_end"] == i2["target_end"]


def test_a_bad_map_output_is_reported():
    @dataclass(frozen=True)
    class Broken(WrappedMap):
        def controls(self, gamma):
            a, d = numpy_controls(self.inner, np.asarray(gamma))
            return a, -d - 1.0

    env = gym.make("CiliaWalker1D-v0", vibration=Broken(VibrationMap.bidirectional()))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite and >= 0"):
        env.step(np.array([0.5], np.float32))


def test_trail_is_kept_only_when_rendering_and_comes_out_oldest_first():
    quiet = gym.make("CiliaWalker2D-v0").unwrapped
    assert quiet.core.trail.shape[1] == 0
    env = gym.make("CiliaWalker2D-v0", render_mode="rgb_array", trail_length=5).unwrapped
    env.reset(seed=0)
    seen = [env.core.position[0].copy()]
    for _ in range(7):
        env.step(np.array([1.0], np.float32))
        seen.append(env.core.position[0].copy())
    np.testing.assert_array_equal(env.core.trail_of(0), np.array(seen[-5:]))


def test_unpickled_core_steps_its_own_state():
    env = gym.make("CiliaWalker2D-v0")
    env.reset(seed=2)
    clone = pickle.loads(pickle.dumps(env))
    a = np.array([0.4], np.float32)
    for _ in range(20):
        o1 = env.step(a)[0]
        o2 = clone.step(a)[0]
    np.testing.assert_array_equal(o1, o2)
    assert clone.unwrapped.core.state.time[0] == env.unwrapped.core.state.time[0] > 0


def test_the_power_law_is_the_docstring_formula():
    gamma = np.linspace(0.0, 7.0, 2001)
    for m in (VibrationMap.bidirectional(), VibrationMap.isotropic(), VibrationMap(noise=0.3)):
        for got, want in zip(m.controls(gamma), numpy_controls(m, gamma), strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-14, atol=0.0)


@pytest.mark.parametrize("env_id", ["CiliaWalker1D-v0", "CiliaWalker2D-v0"])
def test_single_envs_and_a_vector_envs_sub_envs_agree(env_id):
    """Single envs (serial kernel) replay a 5-env vector env's sub-envs (threaded) bit for bit."""
    vec = gym.make_vec(
        env_id,
        num_envs=5,
        vectorization_mode="vector_entry_point",
        nudges=True,
        autoreset_mode="Disabled",
    )
    singles = [gym.make(env_id, nudges=True) for _ in range(5)]
    assert vec.unwrapped.core.solid.kernel is not singles[0].unwrapped.core.solid.kernel
    obs, _ = vec.reset(seed=11)
    for b, env in enumerate(singles):
        np.testing.assert_array_equal(env.reset(seed=11 + b)[0], obs[b])
    rng = np.random.default_rng(0)
    for _ in range(60):
        actions = rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
        obs, reward, *_ = vec.step(actions)
        for b, env in enumerate(singles):
            o, r, *_ = env.step(actions[b])
            np.testing.assert_array_equal(o, obs[b])
            assert r == reward[b]


def test_a_numpy_map_beyond_the_checked_drive_is_held_to_the_stability_bound():
    """The step checks the drives the constructor could not see, against the true bound.

    dt = 0.01 t0 and tau_n = 0.5 allow drives below 2 tau_n / dt = 100 (no nudges); this map
    drives hardest below Gamma = 5, so the constructor's check at gamma_max passes either way,
    and 99.5 is inside the bound (not if the drive at gamma_max, 1, were added to it).
    """

    @dataclass(frozen=True)
    class Fast(WrappedMap):
        drive: float = 1.0

        def controls(self, gamma):
            g = np.asarray(gamma, dtype=np.float64)
            return np.where(g < 5.0, self.drive, 1.0), np.zeros(g.shape)

    inner = VibrationMap.bidirectional()
    env = gym.make("CiliaWalker1D-v0", vibration=Fast(inner, drive=99.5), physics_dt=0.005)
    assert env.unwrapped.core.dt == pytest.approx(0.01)
    env.reset(seed=0)
    env.step(np.array([0.0], np.float32))  # 99.5 < 100: runs
    env = gym.make("CiliaWalker1D-v0", vibration=Fast(inner, drive=120.0), physics_dt=0.005)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unstable"):
        env.step(np.array([0.0], np.float32))


def test_constants_are_named_and_complete():
    """The compiled calls' constants: every field by name, a missing or unknown one rejected."""
    env = gym.make("CiliaWalker2D-v0", nudges=True).unwrapped
    consts = env.core._bound.consts[0]
    assert consts["dim"] == 2
    assert consts["n_nudges"] == 3
    assert bool(consts["use_table"])
    assert consts["torque_scale"] == env.core.config.torque_max * env.core.design.inertia
    values = {name: 0 for name in CONSTANTS.names}
    make_constants(**values)
    with pytest.raises(TypeError, match="missing \\['dim'\\]"):
        make_constants(**{k: v for k, v in values.items() if k != "dim"})
    with pytest.raises(TypeError, match="unknown \\['dims'\\]"):
        make_constants(**values, dims=2)


def test_interval_functions_are_compiled_once_per_scene_and_task():
    """One set of compiled calls per (dim, task code), named after both; bad keys rejected."""
    from cilia_envs.envs.task_rules import MOTION_TASK, SHUTTLE_TASK
    from cilia_envs.envs.walker_interval import interval_functions

    calls = interval_functions(1, SHUTTLE_TASK)
    assert calls is interval_functions(1, SHUTTLE_TASK)
    assert calls.finish.py_func.__name__ == "finish_interval_1d_shuttle"
    assert interval_functions(2, MOTION_TASK).observe.py_func.__name__ == "observe_rows_2d_modes"
    env = gym.make("CiliaWalker2D-v0").unwrapped
    assert env.core._bound.calls is interval_functions(2, MOTION_TASK)
    with pytest.raises(ValueError, match="dim must be 1 or 2"):
        interval_functions(3, SHUTTLE_TASK)
    with pytest.raises(ValueError, match="task_code must be one of"):
        interval_functions(1, 42)


@pytest.mark.parametrize("scheme", ["heun", "euler", "symplectic"])
def test_the_scheme_option_steps_the_engine_with_that_scheme(scheme):
    env, got, want, _ = replay("CiliaWalker2D-v0", 20, 4, scheme=scheme, physics_dt=0.005)
    assert env.core.solid.params.scheme == scheme
    for (_, _, _, y), (y_ref, *_) in zip(got, want, strict=True):
        np.testing.assert_array_equal(y, y_ref)
    _, got_default, _, _ = replay("CiliaWalker2D-v0", 20, 4, physics_dt=0.005)  # Heun
    differs = not np.array_equal(got[-1][3], got_default[-1][3])
    assert differs == (scheme != "heun")  # another scheme, another path
    with pytest.raises(ValueError, match="scheme must be one of"):
        gym.make("CiliaWalker2D-v0", scheme="rk4")


@pytest.mark.parametrize(
    ("template", "bundles", "trailing"),
    [
        ("_finish_interval", ("FinishArgs",), ["active"]),
        ("_observe_rows", ("ObserveArgs",), ["rows"]),
    ],
)
def test_each_argument_bundle_is_its_templates_parameters_in_order(template, bundles, trailing):
    """A core calls ``f(*bundles, *call_args)``: the bundles' fields come first, by name."""
    import inspect

    from cilia_envs.envs import walker_interval

    names = list(inspect.signature(getattr(walker_interval, template)).parameters)
    fields = [name for bundle in bundles for name in getattr(walker_interval, bundle)._fields]
    assert names == [*fields, *trailing]
