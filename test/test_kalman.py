# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""estimation.kalman.KalmanFilter gives bit for bit what filterpy's KalmanFilter gives."""

import subprocess
import sys

from brake_monitor.estimation.kalman import KalmanFilter
import numpy as np
import pytest


def test_same_numbers_as_filterpy():
    filterpy = pytest.importorskip('filterpy.kalman')
    rng = np.random.default_rng(11)
    n = 5
    ours, ref = KalmanFilter(dim_x=n, dim_z=1), filterpy.KalmanFilter(dim_x=n, dim_z=1)
    x0 = rng.normal(size=(n, 1))
    ours.x, ref.x = x0.copy(), x0.copy()
    p0 = np.diag(rng.uniform(1.0, 5.0, n))
    ours.P, ref.P = p0.copy(), p0.copy()
    for step in range(200):
        f = np.eye(n) + 0.01 * rng.normal(size=(n, n))
        q = np.diag(rng.uniform(0.0, 0.1, n))
        if step % 2:
            u = rng.normal(size=(n, 1))
            ours.predict(u=u, B=np.eye(n), F=f, Q=q)
            ref.predict(u=u, B=np.eye(n), F=f, Q=q)
        else:
            ours.predict(F=f, Q=q)
            ref.predict(F=f, Q=q)
        h = rng.normal(size=(1, n))
        z, r = np.array([[rng.normal()]]), np.array([[rng.uniform(0.1, 2.0)]])
        ours.update(z, R=r, H=h)
        ref.update(z, R=r, H=h)
        assert np.array_equal(ours.x, ref.x) and np.array_equal(ours.P, ref.P), step


def test_the_estimator_does_not_import_scipy():
    """Issue 11: filterpy.kalman imports scipy (+72 MB); the estimator needs numpy only."""
    code = ('import sys; import brake_monitor.estimation.estimator, '
            'brake_monitor.advice.advisor; print("scipy" in sys.modules, '
            '"filterpy" in sys.modules)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ['False', 'False']
