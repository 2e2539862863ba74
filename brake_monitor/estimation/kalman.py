# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The linear Kalman filter the grade and drum filters use, without scipy.

The same equations, in the same floating-point order, as filterpy's ``KalmanFilter.predict``
and ``KalmanFilter.update`` (Joseph-form covariance update), so estimates are bit for bit what
filterpy gives (``test/test_kalman.py`` compares the two). filterpy's package imports scipy
(``filterpy.common``, ``filterpy.stats``) even for this class, which costs every process that
holds an estimator about 72 MB (issue 11); only numpy is needed here.
"""

from typing import Optional

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class KalmanFilter:
    """State ``x`` (dim_x, 1) and covariance ``P``; predict with F, Q (and B u), update with z."""

    def __init__(self, dim_x: int, dim_z: int) -> None:
        self.dim_x = dim_x
        self.dim_z = dim_z
        self.x: Array = np.zeros((dim_x, 1))
        self.P: Array = np.eye(dim_x)
        self._eye = np.eye(dim_x)

    def predict(self, u: Optional[Array] = None, B: Optional[Array] = None,
                F: Optional[Array] = None, Q: Optional[Array] = None) -> None:
        """Propagate: x = F x (+ B u), P = F P F^T + Q (filterpy's order)."""
        f = self._eye if F is None else F
        q = np.zeros((self.dim_x, self.dim_x)) if Q is None else Q
        if B is not None and u is not None:
            self.x = np.dot(f, self.x) + np.dot(B, u)
        else:
            self.x = np.dot(f, self.x)
        self.P = 1.0 * np.dot(np.dot(f, self.P), f.T) + q

    def update(self, z: Array, R: Array, H: Array) -> None:
        """Correct with measurement ``z``: gain K = P H^T S^-1, Joseph-form P."""
        y = z - np.dot(H, self.x)
        pht = np.dot(self.P, H.T)
        s = np.dot(H, pht) + R
        k = np.dot(pht, np.linalg.inv(s))
        self.x = self.x + np.dot(k, y)
        i_kh = self._eye - np.dot(k, H)
        self.P = np.dot(np.dot(i_kh, self.P), i_kh.T) + np.dot(np.dot(k, R), k.T)
