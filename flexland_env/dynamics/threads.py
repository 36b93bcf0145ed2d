"""One BLAS thread for the dynamics' small dense and band solves (a second one gains nothing there and only spins)."""

from __future__ import annotations

from functools import cache

from threadpoolctl import ThreadpoolController


@cache
def _controller() -> ThreadpoolController:
    """The process' thread pools, found once (finding them reads the loaded libraries: about a millisecond)."""
    return ThreadpoolController()


def one_blas_thread():
    """A context manager that holds the BLAS libraries to one thread inside it (``threadpoolctl``)."""
    return _controller().limit(limits=1, user_api="blas")
