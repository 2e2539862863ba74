# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The plausibility layer between decoding and estimation: a physical range per measurement.

A decoded value can be valid J1939 and still impossible for a truck (an AMB frame saying
0 kPa or 1,735 deg C, an open thermocouple at -273 deg C, a combination weight of 10 kg, a
wheel speed jumping to 251 km/h). :class:`Plausibility` is the table the
:class:`~brake_monitor.estimation.estimator.Estimator` checks every Measurement against before
using it, in the offline replay and in the ``estimator`` node alike: a row
``(minimum, maximum, max_rate)`` per measurement name, in the measurement's SI unit, from the
parameters ``plausibility.<name>`` (schema: :data:`brake_monitor.settings.schema.
PLAUSIBILITY_SIGNALS`; defaults: ``config/plausibility.yaml``). A value outside
``[minimum, maximum]``, NaN or infinite, or changing faster than ``max_rate`` per second since
the last accepted value of that name (0: no rate limit) is dropped and counted per name.

The weight signals' maximum is also capped at ``plausibility.mass_max_factor`` times
``vehicle.mass_kg``. Names without a row (proprietary signals) must be finite. The row of
``drum_temperature_c`` serves every thermocouple ``drum_temperature_c.<group>``.
"""

from __future__ import annotations

from dataclasses import dataclass
import sys
from typing import Any, Optional

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX
from brake_monitor.settings.schema import PLAUSIBILITY_SIGNALS

NODE = 'estimator'
PREFIX = 'plausibility.'
_SCALARS = ('mass_max_factor', 'brake_switch_sigma', 'brake_switch_sigma_s')
#: Estimator counters: values dropped in total, and per signal (prefix + measurement name).
COUNTER = 'implausible'
COUNTER_PREFIX = 'implausible.'
#: Measurements whose maximum is also capped at mass_max_factor x vehicle.mass_kg.
WEIGHT_SIGNALS = ('gross_combination_weight_kg', 'powered_vehicle_weight_kg')
_THERMOCOUPLE_ROW = DRUM_TEMPERATURE_PREFIX.rstrip('.')
#: One row of the table: (minimum, maximum, max_rate per second; 0 = no rate limit).
Row = tuple[float, float, float]
_FINITE: Row = (-sys.float_info.max, sys.float_info.max, 0.0)


@dataclass(frozen=True)
class PlausibilityLimits:
    """
    The table: ``rows`` maps a measurement name to ``(minimum, maximum, max_rate)`` (SI).

    Also the brake-switch check's two parameters (used by the Estimator, ``_switch_disagrees``).
    """

    rows: dict
    mass_max_factor: float
    brake_switch_sigma: float
    brake_switch_sigma_s: float

    @staticmethod
    def parameter_names() -> list:
        """Return every ``plausibility.*`` parameter name this reads (node ``estimator``)."""
        return [PREFIX + s for s, _ in PLAUSIBILITY_SIGNALS] + [
            PREFIX + s for s in _SCALARS]

    @classmethod
    def from_params(cls, params: dict[str, Any], vehicle_mass_kg: float,
                    source: ParameterSource = None) -> PlausibilityLimits:
        """Build from a flat parameter dict (``plausibility.*``); ConfigError names a row."""
        from brake_monitor.settings.files import check_value
        from brake_monitor.settings.schema import SCHEMA
        values = {}
        for name in cls.parameter_names():
            if name not in params:
                raise ConfigError(name, 'not set (no default in config/ and none given)', source)
            values[name] = check_value(SCHEMA[(NODE, name)], params[name], source)
        scalars = {s: values.pop(PREFIX + s) for s in _SCALARS}
        factor = scalars['mass_max_factor']
        rows = {}
        for name, value in values.items():
            lo, hi, rate = value
            if not lo < hi:
                raise ConfigError(name, f'minimum {lo:g} is not below maximum {hi:g}', source)
            if rate < 0.0:
                raise ConfigError(name, f'max_rate {rate:g} is negative (0: no limit)', source)
            signal = name[len(PREFIX):]
            if signal in WEIGHT_SIGNALS:
                hi = min(hi, factor * vehicle_mass_kg)
                if not lo < hi:
                    raise ConfigError(name, f'minimum {lo:g} kg is not below mass_max_factor x '
                                      f'vehicle.mass_kg = {hi:g} kg', source)
            rows[signal] = (lo, hi, rate)
        return cls(rows, **scalars)


class Plausibility:
    """
    Check Measurements against :class:`PlausibilityLimits`; count what is dropped, per name.

    :meth:`accept` is on the estimator's hot path (one dict look-up and one chained comparison
    per measurement; rate-limited names also keep their last accepted value).
    """

    def __init__(self, limits: PlausibilityLimits, counters: Optional[dict] = None):
        self.limits = limits
        self.rows = dict(limits.rows)  # name -> (min, max, max_rate); grows with new names
        # rate-limited name -> (timestamp, value) last accepted
        self._last: dict[str, tuple[float, float]] = {}
        # Counts go into ``counters`` (the Estimator's, so that its diagnostics see them):
        # 'implausible' in total and 'implausible.<name>' per signal.
        self.counters = {} if counters is None else counters
        self.counters.setdefault(COUNTER, 0)

    def _row(self, name: str) -> Row:
        """Return the row of ``name`` (added on first use for thermocouples, unknown names)."""
        if name.startswith(DRUM_TEMPERATURE_PREFIX):
            row = self.rows[_THERMOCOUPLE_ROW]
        else:
            row = _FINITE
        self.rows[name] = row
        return row

    def accept(self, timestamp: float, name: str, value: float) -> bool:
        """Return True when ``value`` of ``name`` at ``timestamp`` is plausible, else count it."""
        row = self.rows.get(name)
        if row is None:
            row = self._row(name)
        lo, hi, rate = row
        if lo <= value <= hi:  # False for NaN
            if not rate:
                return True
            last = self._last.get(name)
            if last is None or abs(value - last[1]) <= rate * (timestamp - last[0]):
                self._last[name] = (timestamp, value)
                return True
        c = self.counters
        c[COUNTER] += 1
        key = COUNTER_PREFIX + name
        c[key] = c.get(key, 0) + 1
        return False

    @property
    def dropped(self) -> dict:
        """Return ``{measurement name: values dropped}``."""
        return dropped_counts(self.counters)


def dropped_counts(counters: dict) -> dict:
    """Return ``{measurement name: values dropped}`` from an Estimator's ``counters``."""
    n = len(COUNTER_PREFIX)
    return {k[n:]: v for k, v in counters.items() if k.startswith(COUNTER_PREFIX)}


def format_dropped(dropped: dict) -> str:
    """Return ``name n, name n`` of the dropped counts, most first ('' when none)."""
    items = sorted(dropped.items(), key=lambda kv: (-kv[1], kv[0]))
    return ', '.join(f'{name} {n}' for name, n in items)
