"""Helpers of the tests that start a real process and interrupt it."""

import signal


def default_sigint() -> None:
    """``preexec_fn`` of a child that a test sends SIGINT: restore its default disposition.

    A shell that starts the tests as a background job ignores SIGINT, and a child inherits
    that: Python then installs no ``KeyboardInterrupt`` handler and the signal does nothing.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
