"""One-line errors for the scripts ``agents/train.py``, ``train_swarm.py`` and ``evaluate.py``.

The scripts report a mistake in what they were given the way the ``cilia-envs`` command line
does (:mod:`cilia_envs.cli`): one line on stderr, ``<script>: error: <what is wrong and what is
allowed>``, and exit status 2, no traceback; ``--debug`` shows the traceback instead. Ctrl-C ends
a script with one line and status 130. The contract, for a script's ``__main__`` block::

    if __name__ == "__main__":
        sys.exit(run_main(main, "agents/train.py"))

:func:`run_main` calls ``main(argv)`` and turns the exceptions of :data:`USER_ERRORS` into that
line. ``main`` itself raises them (a caller in Python, a test, gets the exception); so that
nothing is started on a bad argument, the scripts check what they are given with the helpers
here before any folder is made or any env is stepped:

* :func:`check_env_id`: an env id the scripts know (else the ids they do);
* :func:`check_env_kwargs`: env arguments the env takes (:func:`env_arguments`) and accepts;
* :func:`check_output_folder` / :func:`check_output_file`: a folder that is, or can be made, a
  writable folder (not a file); a file whose folder can be written and that is not a folder;
* :func:`check_run_folder`: a run folder of ``agents/train.py`` or ``agents/train_swarm.py``
  that holds its record and its ``model.zip``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

from cilia_envs.cli.paths import check_output_folder as _check_output_folder
from cilia_envs.errors import DependencyNotInstalled, OutputLocked, SimulationDiverged

__all__ = [
    "USER_ERRORS",
    "ScriptError",
    "add_debug_option",
    "check_env_id",
    "check_env_kwargs",
    "check_output_file",
    "check_output_folder",
    "check_run_folder",
    "env_arguments",
    "known_env_ids",
    "one_line",
    "run_main",
]

#: Exit status of a refused argument (argparse's own).
USAGE_STATUS = 2
#: Exit status after Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED_STATUS = 130
#: The option that shows the traceback instead of the one line (spelled in full).
DEBUG_OPTION = "--debug"
#: Files a run folder records how it was trained in: ``agents/train.py``'s,
#: ``agents/train_swarm.py``'s.
RUN_RECORDS = ("args.yml", "args.json")


class ScriptError(ValueError):
    """What a user gave a script is wrong; the message names it and what is allowed."""


#: Exceptions :func:`run_main` reports as one line: a refused value (:class:`ScriptError` and
#: every other ``ValueError``), a missing optional dependency (its message names the extra), a
#: diverged simulation, a locked output folder.
USER_ERRORS: tuple[type[BaseException], ...] = (
    ValueError,
    DependencyNotInstalled,
    SimulationDiverged,
    OutputLocked,
)


def add_debug_option(parser: argparse.ArgumentParser) -> None:
    """Add :data:`DEBUG_OPTION` to ``parser`` (read by :func:`run_main`, listed in ``--help``)."""
    parser.add_argument(
        DEBUG_OPTION, action="store_true", help="show the full traceback of an error"
    )


def one_line(exc: BaseException) -> str:
    """``exc``'s message on one line (its lines joined with ``"; "``, blank ones dropped)."""
    lines = [line.strip() for line in str(exc).splitlines()]
    return "; ".join(line for line in lines if line)


def run_main(
    main: Callable[[list[str]], object], prog: str, argv: Sequence[str] | None = None
) -> int:
    """Run ``main(argv)``; return the process's exit status.

    * ``main`` returns: its value if it is an ``int``, else 0;
    * it raises one of :data:`USER_ERRORS`: ``"<prog>: error: <message>"`` on stderr (one
      line, :func:`one_line`), status 2;
    * Ctrl-C (``KeyboardInterrupt``): ``"<prog>: <message>"`` (``"interrupted"`` without one)
      on stderr, status 130;
    * with :data:`DEBUG_OPTION` in ``argv`` both are re-raised (the traceback); any other
      exception always is. ``SystemExit`` (argparse's refusals, with their usage) passes.

    Args:
        main: the script's ``main``; it gets ``argv`` as a list.
        prog: how the line names the script (``"agents/train.py"``).
        argv: the arguments (default: ``sys.argv[1:]``).
    """
    args = list(sys.argv[1:] if argv is None else argv)
    debug = DEBUG_OPTION in args
    try:
        status = main(args)
    except KeyboardInterrupt as stop:
        if debug:
            raise
        print(f"{prog}: {one_line(stop) or 'interrupted'}", file=sys.stderr)
        return INTERRUPTED_STATUS
    except USER_ERRORS as exc:
        if debug:
            raise
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return USAGE_STATUS
    return status if isinstance(status, int) and not isinstance(status, bool) else 0


def known_env_ids(parallel: bool = True) -> tuple[str, ...]:
    """The env ids the scripts run: cilia_envs's registered Gymnasium ids, then its others.

    The others: the PettingZoo envs of :data:`agents.protocol.PARALLEL_ENVS` (with ``parallel``).
    """
    import gymnasium as gym

    import cilia_envs  # noqa: F401  (registers the envs)

    ours = [k for k, spec in gym.registry.items() if str(spec.entry_point).startswith("cilia_envs")]
    if not parallel:
        return tuple(ours)
    from agents.protocol import PARALLEL_ENVS

    return (*ours, *PARALLEL_ENVS)


def check_env_id(env_id: str, allowed: Iterable[str] | None = None, option: str = "--env") -> None:
    """Check that ``env_id`` is one of ``allowed``.

    Without ``allowed``: any registered Gymnasium id or a PettingZoo env of
    :data:`agents.protocol.PARALLEL_ENVS`.

    Raises:
        ScriptError: ``"<option> <id>: unknown env id; one of <ids>"`` (the ids of ``allowed``,
            or :func:`known_env_ids`).
    """
    if allowed is not None:
        ids = tuple(allowed)
        if env_id in ids:
            return
    else:
        import gymnasium as gym

        from agents.protocol import PARALLEL_ENVS

        if env_id in gym.registry or env_id in PARALLEL_ENVS:
            return
        ids = known_env_ids()
    raise ScriptError(f"{option} {env_id}: unknown env id; one of {', '.join(ids)}")


def env_arguments(env_id: str) -> frozenset[str] | None:
    """The argument names ``env_id`` accepts (its config's fields); None if it does not say."""
    import gymnasium as gym

    from agents.protocol import PARALLEL_ENVS

    if env_id in PARALLEL_ENVS:
        from cilia_envs.envs.swarm_config import SwarmConfig

        return frozenset(f.name for f in fields(SwarmConfig))
    creator = gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)
    config_class = getattr(creator, "config_class", None)
    if config_class is None:
        return None
    return frozenset(f.name for f in fields(config_class)) | {"max_episode_steps"}


def check_env_kwargs(
    env_id: str, env_kwargs: Mapping[str, Any], option: str = "--env-kwargs"
) -> None:
    """Check that ``env_id`` takes ``env_kwargs``: every name (:func:`env_arguments`) and value.

    The env is made once with them (and closed), so a value it refuses is found here, not in
    a run.

    Raises:
        ScriptError: ``"<option>: <env> has no argument(s) <names>; it takes <names>"``, or
            ``"<option> <kwargs>: <the env's own message>"``.
    """
    import gymnasium as gym

    from agents.protocol import PARALLEL_ENVS

    accepted = env_arguments(env_id)
    unknown = sorted(set(env_kwargs) - accepted) if accepted is not None else []
    if unknown:
        raise ScriptError(
            f"{option}: {env_id} has no argument(s) {', '.join(unknown)}; it takes "
            f"{', '.join(sorted(accepted or ()))}"
        )
    try:
        if env_id in PARALLEL_ENVS:
            from agents.protocol import ParallelEpisodes

            ParallelEpisodes(env_id, 1, env_kwargs).close()
        else:
            gym.make(env_id, **dict(env_kwargs)).close()
    except (TypeError, ValueError) as err:
        given = " ".join(f"{k}:{v}" for k, v in env_kwargs.items())
        raise ScriptError(f"{option} {given}: {env_id} refuses them: {one_line(err)}") from None


def check_output_folder(path: Path | str, option: str) -> None:
    """Check that ``path`` is, or can be created as, a folder this user can write in.

    Nothing is created (:func:`cilia_envs.cli.paths.check_output_folder`).

    Raises:
        ScriptError: ``"<option> <path>: <what is wrong>"`` (a file where the folder should be,
            no permission, a read-only file system).
    """
    try:
        _check_output_folder(Path(path), option)
    except ValueError as err:
        raise ScriptError(str(err)) from None


def check_output_file(path: Path | str, option: str) -> None:
    """Check that the file ``path`` can be written: not a folder, in a writable folder.

    Raises:
        ScriptError: ``"<option> <path>: ..."``.
    """
    path = Path(path)
    if path.is_dir():
        raise ScriptError(f"{option} {path}: it is a folder; give a file name")
    check_output_folder(path.parent, option)


def check_run_folder(path: Path | str, option: str) -> Path:
    """Check that ``path`` is a finished run folder, or the ``model.zip`` of one; return the folder.

    A run folder holds its record (``args.yml`` of ``agents/train.py`` or ``args.json`` of
    ``agents/train_swarm.py``) and its ``model.zip``.

    Raises:
        ScriptError: ``"<option> <path>: <what is missing>"``.
    """
    path = Path(path)
    if not path.exists():
        raise ScriptError(f"{option} {path}: no such run folder")
    folder = path if path.is_dir() else path.parent
    if not path.is_dir() and path.name != "model.zip":
        raise ScriptError(f"{option} {path}: a file; give a run folder (or its model.zip)")
    if not any((folder / name).is_file() for name in RUN_RECORDS):
        raise ScriptError(
            f"{option} {path}: not a run folder (no args.yml of agents/train.py or args.json "
            "of agents/train_swarm.py)"
        )
    if not (folder / "model.zip").is_file():
        resume = (
            f"; agents/train.py --resume {folder} continues it from a checkpoint"
            if (folder / RUN_RECORDS[0]).is_file()
            else ""
        )
        raise ScriptError(f"{option} {path}: no model.zip (the run never finished{resume})")
    return folder
