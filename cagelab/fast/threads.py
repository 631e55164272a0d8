"""The number of threads of the compiled paths (``cagelab.fast_*``)."""
from __future__ import annotations

from contextlib import contextmanager

import numba

__all__ = ["numba_threads"]


@contextmanager
def numba_threads(threads=None):
    """Run the body with numba's thread count set to ``threads``, then restore it.

    Parameters
    ----------
    threads : int, optional
        1 .. ``numba.config.NUMBA_NUM_THREADS``; default: numba's current setting.

    Yields
    ------
    int
        The thread count in use.

    Raises
    ------
    ValueError
        For a number of threads out of range.
    """
    threads = numba.get_num_threads() if threads is None else int(threads)
    if not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
        raise ValueError(f"threads must be between 1 and {numba.config.NUMBA_NUM_THREADS} "
                         f"(numba.config.NUMBA_NUM_THREADS), got {threads}.")
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        yield threads
    finally:
        numba.set_num_threads(previous)
