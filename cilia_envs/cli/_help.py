"""Docstrings as ``--help`` text: the reStructuredText markup taken out.

A subcommand's module docstring is its ``--help`` description. Written, like every docstring
of the package, in reStructuredText, it keeps its markup in the source and :func:`plain_text`
removes it for the terminal.
"""

from __future__ import annotations

import re

#: A Sphinx role (``:func:``, ``:py:class:``, ...) and its backquoted target (group 2).
_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`(~?)([^`]+)`")
#: An inline literal (text in double backquotes) or interpreted text (single backquotes).
_LITERAL = re.compile(r"``(.+?)``|`([^`]+)`", re.DOTALL)


def plain_text(rst: str | None) -> str:
    """``rst`` without its roles and literal markup.

    A role becomes its target: the target's last dotted part when it starts with ``~``, the
    title when it has one (``title <target>``). A literal or interpreted text becomes its text.
    Anything else (line breaks included) is kept.
    """

    def role(match: re.Match[str]) -> str:
        short, target = match.groups()
        titled = re.fullmatch(r"(.+?)\s*<[^>]+>", target)
        if titled:
            return titled.group(1)
        return target.rsplit(".", 1)[-1] if short else target

    text = _ROLE.sub(role, rst or "")
    return _LITERAL.sub(lambda m: m.group(1) or m.group(2), text)
