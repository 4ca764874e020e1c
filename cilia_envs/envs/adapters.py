"""Gymnasium adapters over any :class:`~cilia_envs.envs.interface.EnvCore`: single and vector env.

:class:`CoreEnv` is the single env, the B = 1 case of its core; :class:`CoreVectorEnv` is the
native Gymnasium ``VectorEnv`` over B sub-envs of the same core (one batched engine call per
step), so the two cannot drift apart. A concrete env sets ``core_class`` and
``config_class``: the walker envs (:mod:`~cilia_envs.envs.walker1d`,
:mod:`~cilia_envs.envs.walker2d`) and the single-cilium env (:mod:`~cilia_envs.envs.cilium`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from cilia_envs.envs.arguments import checked_action, make_config
from cilia_envs.envs.decisions import checked_levels
from cilia_envs.envs.interface import EnvCore
from cilia_envs.rendering import HumanRendering


def _check_options(options: dict[str, Any] | None, known: tuple[str, ...]) -> None:
    """``ValueError`` naming the keys of ``options`` that ``reset`` does not know."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ValueError(f"reset got unknown option(s) {unknown}; known: {list(known) or 'none'}")


class _ConfigAttributes:
    """Action validation and config attributes, shared by the single and the vector env."""

    config_class: ClassVar[type[Any]]
    config: Any

    def __getattr__(self, name: str) -> Any:
        """Config fields read as attributes (``env.unwrapped.gamma_max``, ``control_dt``...)."""
        if not name.startswith("_") and name in {f.name for f in fields(self.config_class)}:
            return getattr(self.config, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    _core: EnvCore

    def _single_action_space(self) -> spaces.Space:
        """``Discrete(k)`` with the core's ``gamma_levels``, else ``Box(-1, 1, (n_actions,))``."""
        if self._core.n_levels:
            return spaces.Discrete(self._core.n_levels)
        return spaces.Box(-1.0, 1.0, (self._core.n_actions,), np.float32)

    def _checked(self, action: Any, shape: tuple[int, ...]) -> NDArray[np.float64]:
        """``action`` as a float array (:func:`~cilia_envs.envs.arguments.checked_action`).

        ``shape`` is the action space's. Level indices (``gamma_levels``) become the
        continuous actions of their Gamma, ``shape + (1,)``; the core rejects non-finite
        values and clips.
        """
        if self._core.n_levels:
            indices = checked_levels(action, shape, self._core.n_levels)
            return self._core.actions_of_levels(indices.reshape(-1)).reshape(*shape, 1)
        return checked_action(action, shape)


class CoreEnv(_ConfigAttributes, HumanRendering, gym.Env):
    """A single env: the B = 1 case of its :class:`EnvCore` (see the concrete envs)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    core_class: ClassVar[type[EnvCore]]
    config_class: ClassVar[type[Any]]

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self._core = self.core_class(
            make_config(self.config_class, kwargs), 1, render=render_mode is not None
        )
        self.config = self._core.config
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.config.control_dt}
        self.action_space = self._single_action_space()
        self._action_shape = self.action_space.shape
        low, high = self._core.observation_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._active = np.ones(1, dtype=bool)

    @property
    def core(self) -> EnvCore:
        """The batched core (B = 1): engine state, vibration maps, task."""
        return self._core

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode (see the env docstring's Starting State); no ``options`` are known."""
        _check_options(options, ())
        super().reset(seed=seed)
        self._core.reset_envs(np.array([0]), [self.np_random])
        if self.render_mode == "human":
            self.render()
        return self._core.observe()[0], self._core.info(0)

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Apply ``action`` for one control interval."""
        act = self._checked(action, self._action_shape)
        reward, terminated = self._core.step(act[None, :], self._active)
        if self.render_mode == "human":
            self.render()
        obs = self._core.observation(0)
        return obs, float(reward[0]), bool(terminated[0]), False, self._core.info(0)

    def get_state(self) -> Any:
        """A picklable copy of the env's state (:mod:`~cilia_envs.envs.state`)."""
        from cilia_envs.envs import state

        return state.get_state(self, "env")

    def set_state(self, saved: Any) -> None:
        """Restore :meth:`get_state`'s ``saved`` (``ValueError`` if from another env)."""
        from cilia_envs.envs import state

        state.set_state(self, "env", saved)

    def render(self) -> NDArray[np.uint8] | None:
        """RGB frame (``rgb_array``) or draw into a window (``human``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        return self._present(self._core.draw(0))


class CoreVectorEnv(_ConfigAttributes, VectorEnv):
    """B systems in one batched engine call per step (native Gymnasium ``VectorEnv``).

    Args:
        num_envs: number of sub-envs B.
        max_episode_steps: truncation after this many steps (None: never).
        render_mode: ``"rgb_array"`` or None; ``render()`` returns one frame per sub-env.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default, Gymnasium's), ``SAME_STEP``
            (final observation in ``info["final_obs"]``) or ``DISABLED`` (reset with
            ``options={"reset_mask": mask}``); strings accepted.
        **kwargs: the single env's arguments; ``vibration`` may be one map per sub-env.

    Seeding: ``reset(seed=s)`` seeds sub-env b with ``s + b`` (a list gives one seed per
    sub-env), so sub-env b replays ``gym.make(id).reset(seed=s + b)`` step for step.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    core_class: ClassVar[type[EnvCore]]
    config_class: ClassVar[type[Any]]

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        if max_episode_steps is not None and (
            not isinstance(max_episode_steps, int) or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps must be a positive integer or None, got {max_episode_steps!r}"
            )
        self._core = self.core_class(
            make_config(self.config_class, kwargs), num_envs, render=render_mode is not None
        )
        self.config = self._core.config
        self.num_envs = self._core.n_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = render_mode
        mode = AutoresetMode(autoreset_mode)
        self.metadata = {
            **type(self).metadata,
            "autoreset_mode": mode,
            "render_fps": 1.0 / self.config.control_dt,
        }
        self.single_action_space = self._single_action_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        low, high = self._core.observation_bounds()
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._done = np.zeros(self.num_envs, dtype=bool)

    @property
    def core(self) -> EnvCore:
        """The batched core: engine state, vibration maps, task."""
        return self._core

    def _reseed(self, seed: int | Sequence[int | None] | None) -> None:
        if seed is None:
            seeds: Sequence[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + b for b in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} seeds, got {seed!r}")
        for b, s in enumerate(seeds):
            if s is not None or self._rngs[b] is None:
                self._rngs[b] = seeding.np_random(s)[0]

    def _reset_subset(self, idx: NDArray[np.intp]) -> None:
        self._core.reset_envs(idx, [self._rngs[b] for b in idx])
        self._steps[idx] = 0
        self._done[idx] = False

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset all sub-envs, or those in ``options["reset_mask"]`` (seeding: see the class)."""
        _check_options(options, ("reset_mask",))
        self._reseed(seed)
        mask = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (self.num_envs,):
                raise ValueError(f"reset_mask must have shape ({self.num_envs},)")
        self._reset_subset(np.flatnonzero(mask))
        return self._core.observe(), self._vector_infos()

    def _vector_infos(self) -> dict[str, Any]:
        infos: dict[str, Any] = {}
        everyone = np.ones(self.num_envs, dtype=bool)  # every sub-env has every entry
        for key, value in self._core.infos().items():
            infos[key] = value
            infos[f"_{key}"] = everyone
        return infos

    def step(
        self, actions: Any
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        dict[str, Any],
    ]:
        """Step every sub-env (autoreset as ``metadata["autoreset_mode"]``)."""
        acts = self._checked(actions, self.action_space.shape)
        mode = self.metadata["autoreset_mode"]
        pending = (
            np.flatnonzero(self._done) if mode == AutoresetMode.NEXT_STEP else np.array([], int)
        )
        active = np.ones(self.num_envs, dtype=bool)
        if pending.size:  # reset now and held through this step: the core leaves them as reset
            self._reset_subset(pending)
            active[pending] = False
        reward, terminated = self._core.step(acts, active)
        reward, terminated = reward.copy(), terminated.copy()  # the core reuses its outputs
        self._steps[active] += 1
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            truncated = active & (self._steps >= self.max_episode_steps)
        terminated = terminated & active
        done = terminated | truncated
        obs = self._core.observe()
        infos = self._vector_infos()
        if mode == AutoresetMode.SAME_STEP and done.any():
            # A (B,) object array of per-sub-env observations (None where not done), as
            # Gymnasium's vector envs return it: np.array(list, dtype=object) would build a 2D
            # object array when every sub-env ends on the same step.
            final = np.empty(self.num_envs, dtype=object)
            for b in np.flatnonzero(done):
                final[b] = obs[b]
            infos["final_obs"] = final
            infos["_final_obs"] = done.copy()
            infos["final_info"] = {
                k: v for k, v in infos.items() if not k.startswith(("final", "_final"))
            }
            infos["_final_info"] = done.copy()
            self._reset_subset(np.flatnonzero(done))
            obs = self._core.observe()
            infos.update(self._vector_infos())
        self._done = done
        return obs, reward, terminated, truncated, infos

    def get_state(self) -> Any:
        """A picklable copy of every sub-env's state (:mod:`~cilia_envs.envs.state`)."""
        from cilia_envs.envs import state

        return state.get_state(self, "vector")

    def set_state(self, saved: Any) -> None:
        """Restore :meth:`get_state`'s ``saved`` (``ValueError`` if from another env)."""
        from cilia_envs.envs import state

        state.set_state(self, "vector", saved)

    def render(self) -> tuple[NDArray[np.uint8], ...] | None:
        """One RGB frame per sub-env (``rgb_array``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        return tuple(self._core.draw(b) for b in range(self.num_envs))
