"""The interface between a batched env core and the Gymnasium adapters.

:class:`EnvCore` is what the single env and the native vector env of
:mod:`~cilia_envs.envs.adapters` need from a batched core of B systems (the walker cores of
:mod:`~cilia_envs.envs.walker_core`, the single-cilium core of :mod:`~cilia_envs.envs.cilium`,
the plate core of :mod:`~cilia_envs.envs.plate`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cilia_envs.analysis.modes import Mode
from cilia_envs.envs.decisions import LevelActions
from cilia_envs.envs.tasks import Task
from cilia_envs.physics.compile_ahead import Pending


class EnvCore(LevelActions):
    """B systems advanced together: the interface the single and the vector env drive.

    A core owns the physics state, the task and the per-sub-env outputs of the last control
    interval. It is what its task reads (:class:`~cilia_envs.envs.tasks.TaskCore`):
    ``position``, ``displacement``, ``modes``, ``time_s``, ``rngs``, :attr:`position_limit`
    and :attr:`control_dt`.

    Attributes:
        config: the env's frozen config dataclass, with what the core resolves filled in (the
            walker cores' default ``physics_dt``); the adapters show this one.
        n_envs: number of sub-envs B.
        n_actions: size of one sub-env's action.
        task: the :class:`~cilia_envs.envs.tasks.Task`, spawned for B sub-envs.
        position, displacement: ``(B, dim)`` position and its change over the last interval.
        modes: ``(B,)`` int8 locomotion modes; time_s: ``(B,)`` episode time (s).
        rngs: one generator per sub-env (the one its last reset drew from).
    """

    #: A cold start's compile helper (:mod:`~cilia_envs.physics.compile_ahead`), or None.
    _helper: Pending | None = None

    def _await_helper(self) -> None:
        """Wait for the compile helper, if any: what it compiled is in the cache from then on."""
        if self._helper is not None:
            self._helper.wait()
            self._helper = None

    def _allocate_outputs(self, n: int, dim: int) -> None:
        """Zeroed per-sub-env outputs shared by every core (poses, Gamma, modes, flags, clocks)."""
        self.rngs: list[np.random.Generator] = [np.random.default_rng(0)] * n
        self.position = np.zeros((n, dim))
        self.displacement = np.zeros((n, dim))
        self.gamma = np.zeros(n)
        self.modes = np.full(n, Mode.STATIC, dtype=np.int8)
        self.wall_contact = np.zeros(n, dtype=bool)
        self.diverged = np.zeros(n, dtype=bool)
        self.time_s = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)

    config: Any
    n_envs: int
    n_actions: int
    task: Task
    position: NDArray[np.float64]
    displacement: NDArray[np.float64]
    modes: NDArray[np.int8]
    time_s: NDArray[np.float64]
    rngs: list[np.random.Generator]

    @property
    def position_limit(self) -> float:
        """Largest ``|position|`` a task normalises by (scene units)."""
        raise NotImplementedError

    @property
    def control_dt(self) -> float:
        """Control interval (s), the config's."""
        return self.config.control_dt

    def observation_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(low, high)`` of one sub-env's observation."""
        raise NotImplementedError

    def reset_envs(self, indices: NDArray[np.intp], rngs: Sequence[np.random.Generator]) -> None:
        """Start new episodes for the sub-envs ``indices``, drawing from ``rngs`` (one each)."""
        raise NotImplementedError

    def step(
        self, actions: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Advance every sub-env by one control interval; return rewards and terminations.

        Args:
            actions: ``(B, n_actions)`` already validated and clipped to [-1, 1].
            active: ``(B,)`` the sub-envs that step; the others are held: nothing of theirs
                changes (state, noise, outputs, observation, task), their reward is 0 and
                they do not terminate. The vector env's next-step autoreset holds the sub-envs
                it has just reset; a decision holds those that ended earlier in it.
        """
        raise NotImplementedError

    def observe(self) -> NDArray[np.float32]:
        """``(B, obs_dim)`` float32 observations."""
        raise NotImplementedError

    def infos(self) -> dict[str, NDArray[Any]]:
        """Per-sub-env info arrays (the keys of the single env's ``info``)."""
        raise NotImplementedError

    def interval_infos(self) -> dict[str, NDArray[Any]]:
        """The info arrays of the last interval every walker and cilium core reports (copies).

        ``gamma``, ``mode`` (int64 :class:`~cilia_envs.analysis.modes.Mode`), ``time`` (s),
        ``wall_contact`` and ``diverged``; a core's :meth:`infos` adds its own and its task's.
        """
        return {
            "gamma": self.gamma.copy(),
            "mode": self.modes.astype(np.int64),
            "time": self.time_s.copy(),
            "wall_contact": self.wall_contact.copy(),
            "diverged": self.diverged.copy(),
        }

    def info(self, b: int) -> dict[str, Any]:
        """Info of sub-env ``b`` with plain Python scalars."""
        return {k: v[b].item() for k, v in self.infos().items()}

    def observation(self, b: int) -> NDArray[np.float32]:
        """Sub-env ``b``'s observation."""
        return self.observe()[b]

    def draw(self, b: int) -> NDArray[np.uint8]:
        """RGB frame of sub-env ``b``."""
        raise NotImplementedError
