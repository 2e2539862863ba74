# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Reference numerics for the tests: classic Runge-Kutta, independent of the package's models."""


def rk4(f, y, t_end, n):
    """Return ``y`` after ``t_end`` of ``dy/dt = f(y)``: ``n`` classic RK4 steps of t_end / n."""
    h = t_end / n
    for _ in range(n):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y
