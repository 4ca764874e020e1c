"""Write the ``swarm_v0`` section of ``docs/swarm.md`` from its docstring.

The section lies between the page's ``SWARM_V0_BEGIN`` marker and the ``SWARM_V0_END``
heading: the docstring of :class:`cilia_envs.envs.swarm_env.SwarmParallelEnv`, its frame
(``figures/swarm_v0.png``) after the title line. Only the text is rewritten. The Gymnasium
envs' pages, CiliaSwarm-v0's included, are :mod:`build_env_pages`'.

PYTHONPATH=. python docs/build_swarm_pages.py

``tests/test_docs.py`` checks that the committed pages equal what this writes.
"""

from __future__ import annotations

import inspect
from pathlib import Path

from build_env_pages import DOCS

SWARM_PAGE: Path = DOCS / "swarm.md"
SWARM_V0_BEGIN = (
    "<!-- from here to the Fig 6 section: the docstring of "
    "cilia_envs.envs.swarm_env.SwarmParallelEnv -->"
)
SWARM_V0_END = "## Fig 6"
SWARM_V0_IMAGE = "![swarm_v0: ten walkers after 30 s at Gamma = 1.5](figures/swarm_v0.png)"


def swarm_v0_section() -> str:
    """The text between the markers: the docstring with the frame after its title line."""
    from cilia_envs.envs.swarm_env import SwarmParallelEnv

    title, _, body = inspect.cleandoc(SwarmParallelEnv.__doc__).partition("\n")
    return f"\n{title}\n\n{SWARM_V0_IMAGE}\n{body}\n\n"


def swarm_page_text() -> str:
    """``docs/swarm.md`` with its swarm_v0 section rebuilt from the docstring."""
    page = SWARM_PAGE.read_text()
    head, begin, rest = page.partition(SWARM_V0_BEGIN + "\n")
    _, end, tail = rest.partition(SWARM_V0_END)
    if not (begin and end):
        raise ValueError(f"{SWARM_PAGE} lacks the swarm_v0 markers")
    return head + begin + swarm_v0_section() + end + tail


if __name__ == "__main__":
    SWARM_PAGE.write_text(swarm_page_text())
    print("wrote", SWARM_PAGE)
