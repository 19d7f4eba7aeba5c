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
    # the common case, float arrays of one shape, needs no conversion (checked inline:
    # this runs for every object and bone group of every frame)
    if not (type(tx) is type(ty) is type(rotation_deg) is type(sx) is type(sy) is np.ndarray
            and tx.dtype == ty.dtype == rotation_deg.dtype == sx.dtype == sy.dtype == np.float64
            and tx.shape == ty.shape == rotation_deg.shape == sx.shape == sy.shape):
        tx, ty, rotation_deg, sx, sy = np.broadcast_arrays(
            *(np.asarray(v, dtype=np.float64) for v in (tx, ty, rotation_deg, sx, sy)))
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
