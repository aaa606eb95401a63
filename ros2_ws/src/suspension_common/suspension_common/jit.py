"""Optional compilation of the numeric kernels with numba (pure, no ROS).

``@kernel`` compiles a function with ``numba.njit`` when numba can be imported and
``SUSPENSION_JIT`` is not ``0``; otherwise the function stays plain Python. Kernels are
written so that both give the same numbers (tests compare them); numba only makes them
faster. Compiled code is cached next to the source (``cache=True``), so only the first
process after a change pays the compile time.

    SUSPENSION_JIT=0   run every kernel as plain Python (debugging, or no numba)
"""
from __future__ import annotations

import os

_WANTED = os.environ.get('SUSPENSION_JIT', '1').strip() not in ('0', 'false', 'no', 'off')

try:
    if not _WANTED:
        raise ImportError('SUSPENSION_JIT=0')
    import numba as _numba
except ImportError:
    _numba = None

BACKEND = 'numba' if _numba is not None else 'python'


def kernel(fn=None, *, fastmath=False):
    """Compile ``fn`` (nopython mode, cached) when numba is in use; else return it unchanged.
    ``@kernel(fastmath={'reassoc', 'contract'})``: let the compiler reorder sums and fuse multiply-adds
    (vector instructions, several accumulators) in a kernel whose loops are reductions, without
    assuming away NaN or inf (its guards stay); results then differ from the plain Python ones in the
    last bits only (tests compare them to a tolerance)."""
    if fn is None:
        return lambda f: kernel(f, fastmath=fastmath)
    if _numba is None:
        return fn
    return _numba.njit(cache=True, nogil=True, fastmath=fastmath)(fn)

