"""Runs of a study kept on disk, so that a long study resumes where it stopped.

A run (one scheme at one step, :class:`~cilia_envs.accuracy.scenes.Run`) is written as JSON the
moment it ends, under a name made of its scene, scheme and step and a digest of everything that
decides its result: the scene's name and parameters, the scheme, the step, the number of systems,
the duration and the seed. A study started again with the same directory loads the runs it finds
instead of running them, so a crash or an interrupt loses only the run in progress; changing any
of those inputs changes the name, so a run is never reused for another study.

Choices:

* The digest does not cover the code. After a change of the engine, delete the directory (or
  use another) to measure the new code.
* A file is written to a temporary name and renamed into place, so an interrupted write leaves
  no half file behind. A file that cannot be read back is an error that names it, never a
  silent rerun.
* JSON has no NaN: a group value or wall time that is NaN is stored as ``null`` and read back as
  NaN.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

from cilia_envs.accuracy.scenes import Run, Scene

#: Format of the files; a file of another version is refused.
FORMAT = 1


@dataclass(frozen=True)
class RunRequest:
    """One scheme of a scene at one step: what decides a run's result.

    Attributes:
        scene: the scene (its name and :meth:`~cilia_envs.accuracy.scenes.Scene.parameters`
            enter the digest).
        scheme, dt, systems, duration, seed: the arguments of
            :meth:`~cilia_envs.accuracy.scenes.Scene.run`.
    """

    scene: Scene
    scheme: str
    dt: float
    systems: int
    duration: float
    seed: int

    def digest(self) -> str:
        """A hex digest of everything but the code that decides the result."""
        key = {
            "scene": self.scene.name,
            "parameters": self.scene.parameters(),
            "scheme": self.scheme,
            "dt": float(self.dt),
            "systems": int(self.systems),
            "duration": float(self.duration),
            "seed": int(self.seed),
        }
        text = json.dumps(key, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def path(self, directory: str | Path) -> Path:
        """``directory/<scene>-<scheme>-dt<dt>-<digest>.json``."""
        name = f"{self.scene.name}-{self.scheme}-dt{self.dt:g}-{self.digest()}.json"
        return Path(directory) / name

    def run(self) -> Run:
        """Run it (:meth:`~cilia_envs.accuracy.scenes.Scene.run`)."""
        return self.scene.run(self.scheme, self.dt, self.systems, self.duration, self.seed)


def _nan_to_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _none_to_nan(x: float | None) -> float:
    return math.nan if x is None else float(x)


def save_run(path: str | Path, run: Run) -> None:
    """Write ``run`` to ``path`` (atomically: a temporary file renamed into place)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {
        "format": FORMAT,
        "groups": {k: [_nan_to_none(v) for v in vs] for k, vs in run.groups.items()},
        "pooled": {k: _nan_to_none(v) for k, v in run.pooled.items()},
        "labels": run.labels,
        "wall_seconds": _nan_to_none(run.wall_seconds),
        "diverged": run.diverged,
        "message": run.message,
    }
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data))
    os.replace(tmp, path)


def load_run(path: str | Path) -> Run | None:
    """The run saved at ``path``, or None if there is no file.

    Raises:
        ValueError: the file exists but is not a run of this format (it names the file).
    """
    path = Path(path)
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
        if data.get("format") != FORMAT:
            raise ValueError(f"format {data.get('format')!r}, expected {FORMAT}")
        return Run(
            groups={k: [_none_to_nan(v) for v in vs] for k, vs in data["groups"].items()},
            pooled=dict(data["pooled"]),
            labels={k: list(v) for k, v in data["labels"].items()},
            wall_seconds=_none_to_nan(data["wall_seconds"]),
            diverged=bool(data["diverged"]),
            message=str(data["message"]),
        )
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(
            f"{path} is not a saved run ({exc}); delete it to run that step again"
        ) from exc


def checkpointed_run(request: RunRequest, directory: str | Path | None) -> tuple[Run, bool]:
    """``request.run()``, loaded from ``directory`` if saved there, else run and saved.

    With ``directory=None`` the run is not kept. Returns the run and whether it was loaded.
    """
    if directory is None:
        return request.run(), False
    path = request.path(directory)
    saved = load_run(path)
    if saved is not None:
        return saved, True
    run = request.run()
    save_run(path, run)
    return run, False
