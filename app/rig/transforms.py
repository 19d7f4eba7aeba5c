"""2-D homogeneous transforms shared by the scene and the rig (vectorized over a batch).

:func:`trs_matrices` is the one construction of T · R · S; :mod:`app.scene`
re-exports it (``from app.scene import trs_matrices`` keeps working).
"""

from __future__ import annotations

import numpy as np


def trs_matrices(tx, ty, rotation_deg, sx, sy) -> np.ndarray:
    """T(tx, ty) · R(rotation) · S(sx, sy) for arrays of equal shape ``B``.

    Returns
    -------
    (*B, 3, 3) float64 array.
    """
    args = (tx, ty, rotation_deg, sx, sy)
    shape = np.shape(tx)
    if not all(type(v) is np.ndarray and v.dtype == np.float64 and v.shape == shape
               for v in args):  # (the common case, equal float arrays, needs no work)
        args = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in args))
    tx, ty, rotation_deg, sx, sy = args
    r = np.radians(rotation_deg)
    c, s = np.cos(r), np.sin(r)
    m = np.zeros(tx.shape + (3, 3))
    m[..., 0, 0] = c * sx
    m[..., 0, 1] = -s * sy
    m[..., 0, 2] = tx
    m[..., 1, 0] = s * sx
    m[..., 1, 1] = c * sy
    m[..., 1, 2] = ty
    m[..., 2, 2] = 1.0
    return m
