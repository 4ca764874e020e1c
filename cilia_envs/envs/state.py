"""Save and restore an env: the state behind ``get_state()`` / ``set_state(state)``.

Every env of the package (the Gymnasium envs, CiliaSwarm-v0 included, their native vector envs
and ``swarm_v0``) has ``get_state()``, which returns an :class:`EnvState`, and
``set_state(state)``, which puts the env back to it. Restoring a state and stepping with the
same actions reproduces the original continuation bit for bit: observations, rewards,
terminations, infos and the noise, because the state holds everything a step reads:

* the core's arrays: the engine state (``y``, the per-system noise generator rows ``rng``,
  ``status``, ``time``; for the cilium the chain's ``X``, ``V``, ``t``), the last interval's
  outputs, modes and mode-classifier window, step counters, observation and rendered trail;
* the task's state (the built-in tasks' ``(B, 2)`` array; a user task's attributes, copied);
* every NumPy generator the env draws from at reset and in the task (the env's
  ``np_random``, the vector env's per-sub-env generators), as bit-generator states, with
  which sub-env shares which generator;
* the env's own counters: the vector env's episode steps and autoreset flags, the swarm's
  live agents.

What it does not hold: the configuration (a state is restored into an env made with the same
arguments; :attr:`EnvState.config` lists them, and a mismatch is an error), a human-render
window and the state of Gymnasium wrappers around the env (``TimeLimit``'s step count:
call ``env.unwrapped.get_state()`` and restore into an env that was reset, see
``docs/saving.md``).

The state is a frozen dataclass of NumPy arrays, plain Python values and bit-generator state
dicts: it pickles, and ``get_state`` / ``set_state`` copy, so one state can seed any number of
branches. ``set_state`` checks, before it writes anything, the :data:`STATE_VERSION`, the env
id and kind (``"env"``, ``"vector"`` or ``"swarm"``), the number of sub-envs, the
configuration and every array's shape and dtype, and raises ``ValueError`` saying what
differs.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from cilia_envs.envs.tasks import Task

#: Version of the :class:`EnvState` layout; a state of another version is rejected.
STATE_VERSION = 1
#: The env-level attributes a state holds, per kind (the core's are found by their type).
ENV_FIELDS = {
    "env": ("_np_random", "_np_random_seed"),
    "vector": ("_np_random", "_np_random_seed", "_rngs", "_steps", "_done"),
    "swarm": ("_np_random", "agents"),
}
#: The objects under a core whose arrays and generators a state holds (a part a core does not
#: have is skipped: ``core.swarm`` is the plate env's swarm core).
CORE_PARTS = (
    "core",
    "core.state",
    "core.task",
    "core.mode_observer",
    "core.swarm",
    "core.swarm.state",
)


@dataclass(frozen=True)
class GeneratorRef:
    """Stands for the ``index``-th generator of :attr:`EnvState.generators`."""

    index: int


@dataclass(frozen=True)
class EnvState:
    """A saved env (see the module docstring); pickles and is never changed by ``set_state``.

    Attributes:
        version: :data:`STATE_VERSION` of the code that saved it.
        env_id: the registered id (``"CiliaWalker2D-v0"``, ``"swarm_v0"``) or, for an
            unregistered class, its qualified name.
        kind: ``"env"`` (single), ``"vector"`` (native vector env) or ``"swarm"``.
        num_envs: sub-envs (vector env) or arenas (1 for the single env and the swarm).
        config: ``repr`` of every configuration field, which the target env must share.
        arrays: copies of the arrays, keyed by their path (``"core.state.y"``).
        values: everything else, keyed by path: copies of plain values, a
            :class:`GeneratorRef` or a list of them (None where a sub-env has none yet).
        generators: the bit-generator state dicts (``Generator.bit_generator.state``) of the
            distinct generators, in the order the references number them.
    """

    version: int
    env_id: str
    kind: str
    num_envs: int
    config: dict[str, str]
    arrays: dict[str, np.ndarray]
    values: dict[str, Any]
    generators: tuple[dict[str, Any], ...]


def env_id_of(env: Any) -> str:
    """The id ``env``'s class is registered under (single or vector entry point), else its name."""
    cls = type(env)
    entry = f"{cls.__module__}:{cls.__qualname__}"
    for spec in gym.registry.values():
        if entry in (spec.entry_point, getattr(spec, "vector_entry_point", None)):
            return spec.id
    return str(getattr(env, "metadata", {}).get("name", cls.__qualname__))


def config_fingerprint(config: Any) -> dict[str, str]:
    """``repr`` of each field of a config dataclass, a task or an object without one by type.

    Two envs made with the same arguments have the same fingerprint, in any process. A task
    counts by its type: the state holds the task's attributes (its parameters and state), and
    a user's task may keep state in them, which its ``repr`` would show.
    """
    out = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        text = repr(value)
        if isinstance(value, Task) or " at 0x" in text:  # compare what it is, not where
            text = f"<{type(value).__qualname__}>"
        out[f.name] = text
    return out


def _parts(env: Any, kind: str) -> dict[str, Any]:
    """``path -> object`` of what a state of ``env`` holds.

    That is: the env-level fields of ``kind``, every array and generator of the core and of
    its physics state, and every attribute of its task. The core's arrays are found, not
    listed: an array a core gains later is saved with no change here, and restored in place
    (the compiled kernels are bound to them).
    """
    found: dict[str, Any] = {f"env.{name}": getattr(env, name, None) for name in ENV_FIELDS[kind]}
    for path in CORE_PARTS:
        obj = _resolve(env, path)
        if obj is None:  # the swarm's task is the core's target array
            continue
        for name, value in vars(obj).items():
            keep = isinstance(value, (np.ndarray, np.random.Generator)) or _is_generator_list(value)
            if keep or path == "core.task":  # a task's other attributes are its state too
                found[f"{path}.{name}"] = value
    return found


def _is_generator_list(value: Any) -> bool:
    return (
        isinstance(value, list)
        and any(isinstance(v, np.random.Generator) for v in value)
        and all(v is None or isinstance(v, np.random.Generator) for v in value)
    )


def _resolve(env: Any, path: str) -> Any:
    """The object at ``path`` (``"core.state"``: ``env.core.state``; ``"env.x"``: ``env.x``)."""
    names = path.split(".")
    obj = env
    for name in names[1:] if names[0] == "env" else names:
        obj = getattr(obj, name, None)
    return obj


def get_state(env: Any, kind: str) -> EnvState:
    """Save ``env`` (a single env, a native vector env or the swarm, per ``kind``)."""
    arrays: dict[str, np.ndarray] = {}
    values: dict[str, Any] = {}
    generators: list[dict[str, Any]] = []
    index: dict[int, int] = {}

    def ref(gen: np.random.Generator | None) -> GeneratorRef | None:
        if gen is None:
            return None
        if id(gen) not in index:
            index[id(gen)] = len(generators)
            generators.append(copy.deepcopy(gen.bit_generator.state))
        return GeneratorRef(index[id(gen)])

    for path, value in _parts(env, kind).items():
        if isinstance(value, np.ndarray):
            arrays[path] = value.copy()
        elif isinstance(value, np.random.Generator):
            values[path] = ref(value)
        elif _is_generator_list(value):
            values[path] = [ref(g) for g in value]
        else:
            values[path] = copy.deepcopy(value)
    return EnvState(
        version=STATE_VERSION,
        env_id=env_id_of(env),
        kind=kind,
        num_envs=_num_envs(env, kind),
        config=config_fingerprint(env.config),
        arrays=arrays,
        values=values,
        generators=tuple(generators),
    )


def _num_envs(env: Any, kind: str) -> int:
    return int(env.num_envs) if kind == "vector" else 1


def check_state(env: Any, kind: str, state: Any) -> None:
    """Raise ``ValueError`` unless ``state`` is an :class:`EnvState` that fits ``env``."""
    if not isinstance(state, EnvState):
        raise ValueError(f"state must be an EnvState from get_state(), got {type(state).__name__}")
    if state.version != STATE_VERSION:
        raise ValueError(
            f"state has version {state.version!r}; this code reads version {STATE_VERSION} only"
        )
    here = (env_id_of(env), kind)
    if (state.env_id, state.kind) != here:
        raise ValueError(
            f"state is from {state.env_id!r} ({state.kind}), not from {here[0]!r} ({here[1]})"
        )
    if state.num_envs != _num_envs(env, kind):
        raise ValueError(f"state has {state.num_envs} sub-envs, this env {_num_envs(env, kind)}")
    ours = config_fingerprint(env.config)
    differ = sorted(
        k for k in ours.keys() | state.config.keys() if ours.get(k) != state.config.get(k)
    )
    if differ:
        detail = "; ".join(
            f"{k}: {state.config.get(k)} (state) vs {ours.get(k)} (env)" for k in differ
        )
        raise ValueError(f"state is from an env made with other arguments: {detail}")
    parts = _parts(env, kind)
    expected = {k for k, v in parts.items() if isinstance(v, np.ndarray)}
    if expected != state.arrays.keys() or parts.keys() - expected != state.values.keys():
        missing = sorted((parts.keys()) ^ (state.arrays.keys() | state.values.keys()))
        raise ValueError(f"state does not match this env's layout (entries {missing})")
    for path in expected:
        ours_arr, saved = parts[path], state.arrays[path]
        if ours_arr.shape != saved.shape or ours_arr.dtype != saved.dtype:
            hint = " (the rendered trail: use the same render_mode)" if "trail" in path else ""
            raise ValueError(
                f"state's {path} is {saved.dtype}{saved.shape}, this env's "
                f"{ours_arr.dtype}{ours_arr.shape}{hint}"
            )


def set_state(env: Any, kind: str, state: EnvState) -> None:
    """Put ``env`` back to ``state`` (checked first by :func:`check_state`; nothing is shared)."""
    check_state(env, kind, state)
    generators = [_generator(s) for s in state.generators]

    def value_of(saved: Any) -> Any:
        if isinstance(saved, GeneratorRef):
            return generators[saved.index]
        if isinstance(saved, list) and any(isinstance(v, GeneratorRef) for v in saved):
            return [value_of(v) for v in saved]
        return copy.deepcopy(saved)

    for path, saved in state.arrays.items():
        _resolve(env, path)[...] = saved  # in place: compiled kernels hold these arrays
    for path, saved in state.values.items():
        owner, _, name = path.rpartition(".")
        setattr(_resolve(env, owner), name, value_of(saved))


def _generator(bit_state: dict[str, Any]) -> np.random.Generator:
    """A new generator in the saved bit-generator state."""
    bit_generator = getattr(np.random, bit_state["bit_generator"])()
    bit_generator.state = copy.deepcopy(bit_state)
    return np.random.Generator(bit_generator)
