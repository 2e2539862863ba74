# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The service-brake force from the brake pedal, with a gain learned online (issue 9).

A pneumatic truck's service-brake force at the tyres is close to ``k max(p - p0, 0)`` with p
the chamber pressure, p0 its push-out pressure and k the brake gain (chamber area x lever x
drum brake factor x lining mu / radius). The pedal (EBC1 SPN 521, brake pedal position, 0.4 %
per bit) is the demand: full pedal ~ full application pressure (~ 800 kPa), so in pedal terms::

    F_service = K0 max(kappa lag(u) - omega, 0)    (prior: kappa = 1, omega = u0)

``lag``: first order with the chamber's fill time constant ``service_brake.lag_s`` (0.3 s;
FMVSS 121 S5.3.3 asks the farthest chamber of a truck to reach 60 psi within 0.45 s);
``u0 = service_brake.pedal_threshold_fraction`` the push-out pressure over the full pressure
(20-50 kPa of ~800 kPa: 0.025-0.06; default 0.045 = 36 kPa). ``K0`` the prior gain
(``service_brake.gain_prior_n``, or when 0: vehicle mass x ``full_pedal_decel_mps2`` / (1 -
u0), the full-pedal force of a truck meeting UNECE R13's 5.0 m/s^2 (N3, type-0) with margin:
6.0 m/s^2) and ``kappa`` the relative gain, a state of the grade filter
(:mod:`brake_monitor.estimation.grade`, prior 1 +- ``gain_prior_std_fraction``, random walk
over distance ``gain_change_std_per_sqrt_km``: lining fade, load), learned from force-balance
windows with the pedal applied; ``omega`` the push-out offset, a state too (prior u0 +-
``threshold_std_fraction``): on a descent held by the engine brake the driver's pedal is a
few per cent above the threshold, where 10 kPa of push-out error is half the force.

Once the law is learned (the relative std of its force at the pedal typical of this truck's
braking, a running mean, below ``learned_std_fraction``) the drum filter takes the
pedal's force instead of the energy balance's residual; its error budget is the gain's
(persistent: ``K0 sigma(kappa u - omega)`` from the states' covariance, with the pedal's
quantisation ``0.004 / sqrt(12)``) and a
white part ``white_fraction`` of the force over ``white_time_s`` (the chamber's dynamics and the
drums' spread the linear law leaves out). Otherwise, or with no pedal on the bus, the energy
balance as before (``service_brake_source``: ``energy_balance`` or ``pedal``).
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.settings.typed import ParameterGroup
import numpy as np
from numpy.typing import NDArray

#: Codes of the Estimate's ``service_brake_source`` (CSV, /diagnostics labels).
SERVICE_BRAKE_SOURCES = ('energy_balance', 'pedal')


def service_source_label(code: float) -> str:
    """Return the label of a ``service_brake_source`` code ('energy_balance' if unknown)."""
    i = int(code) if code == code else 0
    return SERVICE_BRAKE_SOURCES[i] if 0 <= i < len(SERVICE_BRAKE_SOURCES) else \
        SERVICE_BRAKE_SOURCES[0]


@dataclass(frozen=True)
class ServiceBrakeParams(ParameterGroup):
    """Parameters of the pedal's service-brake force (node ``estimator``, ``service_brake.*``)."""

    NODE = 'estimator'
    PREFIX = 'service_brake.'

    use_pedal: bool
    pedal_threshold_fraction: float
    lag_s: float
    gain_prior_n: float
    full_pedal_decel_mps2: float
    gain_prior_std_fraction: float
    gain_change_std_per_sqrt_km: float
    learned_std_fraction: float
    pedal_resolution_fraction: float
    white_fraction: float
    white_time_s: float
    threshold_std_fraction: float

    def validate(self, source: ParameterSource = None) -> None:
        """Check what the schema cannot: a gain learned below its prior's std."""
        if self.learned_std_fraction >= self.gain_prior_std_fraction:
            raise ConfigError('service_brake.learned_std_fraction',
                              f'{self.learned_std_fraction:g} is not below '
                              f'service_brake.gain_prior_std_fraction '
                              f'{self.gain_prior_std_fraction:g}: the prior would count as '
                              'learned', source)

    def prior_gain_n(self, mass_kg: float) -> float:
        """Return K0 (N per unit pedal above threshold): the parameter, or from the mass."""
        if self.gain_prior_n > 0.0:
            return self.gain_prior_n
        return mass_kg * self.full_pedal_decel_mps2 / (1.0 - self.pedal_threshold_fraction)


class PedalForce(NamedTuple):
    """The pedal's service-brake force at one step and its error budget (N, N^2 s)."""

    force_n: float
    std_n: float            # persistent (the gain's std, the pedal's quantisation)
    white_psd_n2s: float    # fast errors of the linear law


class PedalChamber:
    """The lagged pedal ``lag(u)`` (see the module docstring), step by step."""

    def __init__(self, params: ServiceBrakeParams) -> None:
        self.params = params
        self._lagged: Optional[float] = None
        self._time: Optional[float] = None
        self._mean_applied = 0.0  # a running mean of lag(u) while applied (error scale)

    def reset(self) -> None:
        """Forget the chamber state (pedal lost)."""
        self._lagged = None
        self._time = None

    def step(self, t: float, pedal: Optional[float]) -> Optional[float]:
        """Return ``lag(u)`` at ``t`` for the held ``pedal`` fraction (None: no pedal known)."""
        if pedal is None or not math.isfinite(pedal):
            self.reset()
            return None
        u = min(max(pedal, 0.0), 1.0)
        last, self._time = self._time, t
        if self._lagged is None or last is None or not t > last:
            self._lagged = u if self._lagged is None else self._lagged
        else:
            lag = self.params.lag_s
            phi = math.exp(-(t - last) / lag) if lag > 0.0 else 0.0
            self._lagged = u + (self._lagged - u) * phi
        if self._lagged > self.params.pedal_threshold_fraction:
            self._mean_applied += 0.02 * (self._lagged - self._mean_applied)
        return self._lagged

    @property
    def typical_applied(self) -> float:
        """Return a running mean of ``lag(u)`` while the pedal was applied (0 before)."""
        return self._mean_applied


def pushed_out(kappa: float, omega: float, lagged: float) -> bool:
    """Return True when the law ``kappa u - omega`` gives a force at lagged pedal ``u``."""
    return kappa * lagged - omega > 0.0


def law_relative_std(kappa: float, omega: float, law_cov: NDArray[np.float64],
                     lagged: float) -> float:
    """
    Return the relative std of the law's force ``kappa u - omega`` at lagged pedal ``u``.

    The learned criterion: on light braking kappa and omega are correlated (a few per cent of
    pedal above the threshold), the force in that range is known better than either.
    Infinite where the law gives no force.
    """
    force = kappa * lagged - omega
    if not force > 0.0:
        return math.inf
    var = (lagged * lagged * float(law_cov[0, 0]) + float(law_cov[1, 1])
           - 2.0 * lagged * float(law_cov[0, 1]))
    return math.sqrt(max(var, 0.0)) / force


def pedal_force(params: ServiceBrakeParams, prior_gain_n: float, kappa: float, omega: float,
                law_cov: NDArray[np.float64], lagged: float,
                typical_lagged: float) -> PedalForce:
    """
    Return the service-brake force ``K0 max(kappa u - omega, 0)``, its persistent std, PSD.

    ``law_cov`` is the 2x2 covariance of ``[kappa, omega]``. The persistent std is taken at
    ``max(u, typical)``: the drum filter's force-error state keeps the law's error between
    applications (with the pedal released it is not coupled to the drums).
    """
    force = prior_gain_n * max(kappa * lagged - omega, 0.0)
    u = max(lagged, typical_lagged)
    var_law = (u * u * float(law_cov[0, 0]) + float(law_cov[1, 1])
               - 2.0 * u * float(law_cov[0, 1]))
    quant = params.pedal_resolution_fraction / math.sqrt(12.0) if force > 0.0 else 0.0
    std = prior_gain_n * math.sqrt(max(var_law, 0.0) + (max(kappa, 0.0) * quant) ** 2)
    white = 2.0 * (params.white_fraction * force) ** 2 * params.white_time_s
    return PedalForce(force, std, white)
