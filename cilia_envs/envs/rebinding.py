"""Pickling a core whose compiled calls are bound to its own arrays.

A core binds its compiled calls to its arrays once (``functools.partial`` over them, views of
its output records); pickled as they are, they would unpickle as copies of the arrays and the
calls would write where nobody reads. :class:`Rebinding` pickles a core without them and binds
them again when it is unpickled.
"""

from __future__ import annotations

from typing import Any, ClassVar


class Rebinding:
    """Mixin: pickle without the attributes :meth:`_bind` makes, then call it again.

    Subclasses list those attributes in :attr:`UNBOUND` (or extend :meth:`unbound_names`) and
    implement :meth:`_bind`.
    """

    #: The attributes :meth:`_bind` makes, left out of the pickle.
    UNBOUND: ClassVar[tuple[str, ...]] = ()

    def _bind(self) -> None:
        """Bind the compiled calls (and views) to the core's arrays."""
        raise NotImplementedError

    def unbound_names(self) -> tuple[str, ...]:
        """The attributes left out of the pickle (:attr:`UNBOUND`)."""
        return self.UNBOUND

    def __getstate__(self) -> dict[str, Any]:
        """The core's attributes without the bound ones."""
        state = self.__dict__.copy()
        for name in self.unbound_names():
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore the attributes, then bind again (:meth:`_bind`)."""
        self.__dict__.update(state)
        self._bind()
