"""Save and restore an env: the state behind ``get_state()`` / ``set_state(state)``.

Every env of the package (the Gymnasium envs, CiliaSwarm-v0 included, their native vector envs
and ``swarm_v0``) has ``get_state()``, which returns an :class:`EnvState`, and
``set_state(state)``, which puts the env back to it. Restoring a state and stepping with the
same actions reproduces the original continuation bit for bit: observations, rewards,
terminations, infos and the noise.

What a state holds is declared, not found. Each class whose attributes are saved lists them
in a class attribute ``STATE_FIELDS`` (a tuple of attribute names): exactly the per-episode
state a step reads and writes, never a constant, a config-derived table, a scratch buffer a
step writes before it reads, a cache or a view of another listed array. The state holds

* the env's own fields, :data:`ENV_FIELDS` per kind: its ``np_random`` (and seed), the vector
  env's per-sub-env generators, episode step counts and autoreset flags, the swarm's live
  agents;
* the declared fields of ``env.core``, followed through every declared field whose value
  declares fields of its own (a *part*): the engine state (``SolidState``: ``y``, ``rng``,
  ``status``, ``time``; ``CiliumState``: ``X``, ``V``, ``t``), the task
  (:attr:`~cilia_envs.envs.tasks.Task.STATE_FIELDS`: its ``state`` array, plus what a user's
  subclass lists), the mode observer, the plate env's swarm core. A field's path from the env
  is its key (``"core.state.y"``, ``"core.swarm.state.rng"``); a part that is None (a core
  made without a mode observer) is saved as None.

An array is copied; a NumPy generator (alone or in a list, one per sub-env) is saved once as
its bit-generator state, with which fields share it; any other value (a user task's counter)
is deep-copied. To have a new core, part or attribute saved, declare it in its class's
``STATE_FIELDS``: an attribute left out is not saved (adding a cache to a core does not change
the state's layout), and ``env.core`` without ``STATE_FIELDS`` is a ``TypeError``.

What it does not hold: the configuration (a state is restored into an env made with the same
arguments; :attr:`EnvState.config` lists them, a task by its type and its parameters, and a
mismatch is an error), a human-render window and the state of Gymnasium wrappers around the
env (``TimeLimit``'s step count: call ``env.unwrapped.get_state()`` and restore into an env
that was reset, see ``docs/saving.md``).

The state is a frozen dataclass of NumPy arrays, plain Python values and bit-generator state
dicts: it pickles, and ``get_state`` / ``set_state`` copy, so one state can seed any number of
branches. ``set_state`` checks, before it writes anything, the :data:`STATE_VERSION`, the env
id and kind (``"env"``, ``"vector"`` or ``"swarm"``), the number of sub-envs, the
configuration, the layout (the declared fields) and every array's shape and dtype, and raises
``ValueError`` saying what differs; arrays are written in place (the compiled kernels are
bound to them), other values are set.

Version 2 (this layout) saves the declared fields only; version 1 saved every array and
generator found on the core and its parts (constants, tables and scratch buffers included)
and every attribute of the task. A version-1 state is rejected.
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
STATE_VERSION = 3
#: The env-level attributes a state holds, per kind (the core's are its ``STATE_FIELDS``).
ENV_FIELDS = {
    "env": ("_np_random", "_np_random_seed"),
    "vector": ("_np_random", "_np_random_seed", "_rngs", "_steps", "_done"),
    "swarm": ("_np_random", "agents"),
}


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
    """``repr`` of each field of a config dataclass; a task by its type and parameters.

    Two envs made with the same arguments have the same fingerprint, in any process. A task
    counts by its type and its parameters (:func:`task_fingerprint`); an object without a
    ``repr`` of its own (``<... at 0x...>``) counts by its type.
    """
    out = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        text = task_fingerprint(value) if isinstance(value, Task) else repr(value)
        if " at 0x" in text:  # compare what it is, not where
            text = f"<{type(value).__qualname__}>"
        out[f.name] = text
    return out


def task_fingerprint(task: Task) -> str:
    """``Type(param=value, ...)``: a task's dataclass fields except its ``STATE_FIELDS``.

    The parameters are configuration, not state (a state does not hold them), so two envs
    whose tasks differ in a parameter do not share states; the fields a task lists in
    ``STATE_FIELDS`` change during an episode and are left out. A task that is not a
    dataclass counts by its type.
    """
    name = type(task).__qualname__
    if not dataclasses.is_dataclass(task):
        return f"<{name}>"
    state = set(type(task).STATE_FIELDS)
    params = (f for f in dataclasses.fields(task) if f.name not in state)
    return f"{name}(" + ", ".join(f"{f.name}={getattr(task, f.name)!r}" for f in params) + ")"


def _parts(env: Any, kind: str) -> dict[str, Any]:
    """``path -> value`` of what a state of ``env`` holds (the module docstring's list).

    The env-level fields of ``kind``, then the declared fields of ``env.core``, followed into
    every part (a field whose value declares ``STATE_FIELDS`` of its own).
    """
    found: dict[str, Any] = {f"env.{name}": getattr(env, name, None) for name in ENV_FIELDS[kind]}
    core = env.core
    if not hasattr(type(core), "STATE_FIELDS"):
        raise TypeError(
            f"{type(core).__qualname__} declares no STATE_FIELDS: list the attributes a "
            "state of it holds (cilia_envs.envs.state)"
        )
    _declared(core, "core", found)
    return found


def _declared(obj: Any, path: str, found: dict[str, Any]) -> None:
    """Add ``obj``'s declared fields under ``path`` to ``found``, parts by their own fields."""
    for name in type(obj).STATE_FIELDS:
        key = f"{path}.{name}"
        try:
            value = getattr(obj, name)
        except AttributeError:
            raise AttributeError(
                f"{type(obj).__qualname__} lists {name!r} in STATE_FIELDS but has no such "
                f"attribute ({key})"
            ) from None
        if hasattr(type(value), "STATE_FIELDS"):
            _declared(value, key, found)
        else:
            found[key] = value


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
