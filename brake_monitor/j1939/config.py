# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
J1939 ingest settings: ``config/j1939.yaml``, parameters of node ``can_ingest``.

Source preference, timeouts and proprietary parameter groups, defined by configuration, not
code.

Proprietary signals are parallel arrays under ``j1939.proprietary.*``, one item per signal;
signals with the same PGN and source address form one group. Each becomes a
:class:`~brake_monitor.j1939.signals.Signal` with ``spn=None`` whose name is its measurement
name (e.g. ``drum_temperature_c.drive``); its scaling must give SI units directly.
"""

from dataclasses import dataclass, field
from os import PathLike
from typing import Any, Mapping, Sequence, Union

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.j1939.signals import check_definition, PgnDef, Signal, SignalTable
from brake_monitor.j1939.signals import STANDARD_PGNS
from brake_monitor.j1939.transport import T1_S
from brake_monitor.measurement import measurement_names

NODE = 'can_ingest'
_P = 'j1939.proprietary.'
PROPRIETARY_ARRAYS = ('measurements', 'units', 'pgn', 'source_address', 'start_bit',
                      'length_bits', 'scale', 'offset', 'minimum', 'maximum', 'encoding')
# encoding -> code family by length ('j1939': the standard not-available/error ranges)
_J1939_FAMILY = {2: 'D', 4: 'M', 8: 'A', 16: 'B', 32: 'C'}


@dataclass(frozen=True)
class J1939Config:
    """Settings of the J1939 layer; :meth:`table` builds the signal table they imply."""

    preferred_sources: dict[str, int] = field(default_factory=dict)  # measurement name -> SA
    fallback_after_s: float = 1.0
    fallback_periods: float = 3.0
    bam_timeout_s: float = T1_S
    proprietary: tuple[PgnDef, ...] = ()  # with source_address set

    def table(self) -> SignalTable:
        """Return the standard signal table plus the proprietary groups."""
        return SignalTable(STANDARD_PGNS, self.proprietary)

    @classmethod
    def from_params(cls, params: Mapping[str, Any],
                    source: ParameterSource = None) -> 'J1939Config':
        """
        Build from flat ``can_ingest`` parameters (``{'j1939.fallback_after_s': 1.0, ...}``).

        Missing names take the dataclass defaults; ``source`` names the file in errors.
        """
        get = params.get
        names = list(get('j1939.preferred_source.measurements', []))
        addresses = list(get('j1939.preferred_source.addresses', []))
        if len(names) != len(addresses):
            raise ConfigError('j1939.preferred_source.addresses',
                              f'has {len(addresses)} items but '
                              f'j1939.preferred_source.measurements has {len(names)}', source)
        proprietary: tuple[PgnDef, ...] = ()
        if get('j1939.proprietary.enabled', False):
            proprietary = _proprietary(params, source)
        known = set(measurement_names()) | {s.name for d in proprietary for s in d.signals}
        preferred: dict[str, int] = {}
        for name, sa in zip(names, addresses):
            if name not in known:
                raise ConfigError('j1939.preferred_source.measurements',
                                  f'{name!r} is not a measurement name', source)
            if name in preferred:
                raise ConfigError('j1939.preferred_source.measurements',
                                  f'{name!r} is listed twice', source)
            preferred[name] = int(sa)
        return cls(preferred_sources=preferred,
                   fallback_after_s=float(get('j1939.fallback_after_s', 1.0)),
                   fallback_periods=float(get('j1939.fallback_periods', 3.0)),
                   bam_timeout_s=float(get('j1939.bam_timeout_s', T1_S)),
                   proprietary=proprietary)


def _proprietary(params: Mapping[str, Any], source: ParameterSource) -> tuple[PgnDef, ...]:
    cols: dict[str, list[Any]] = {}
    for key in PROPRIETARY_ARRAYS:
        if _P + key not in params:
            raise ConfigError(_P + key, 'missing (j1939.proprietary.enabled is true)', source)
        cols[key] = list(params[_P + key])
    n = len(cols['measurements'])
    for key, col in cols.items():
        if len(col) != n:
            raise ConfigError(_P + key, f'has {len(col)} items but {_P}measurements has {n}',
                              source)
    standard = {d.pgn for d in STANDARD_PGNS}
    standard_names = {s.name for d in STANDARD_PGNS for s in d.signals}
    groups: dict[tuple[int, int], list[Signal]] = {}
    seen = set()
    for i in range(n):
        item = {k: cols[k][i] for k in PROPRIETARY_ARRAYS}
        name, pgn, sa = item['measurements'], int(item['pgn']), int(item['source_address'])
        where = f'{_P}measurements[{i}] ({name})'
        if name in seen or name in standard_names:
            raise ConfigError(where, 'measurement name used twice', source)
        seen.add(name)
        if pgn in standard:
            raise ConfigError(f'{_P}pgn[{i}]', f'{pgn:#x} is a standard J1939 PGN', source)
        if (pgn >> 8) & 0xFF < 240 and pgn & 0xFF:
            raise ConfigError(f'{_P}pgn[{i}]', f'{pgn:#x}: a PDU1 PGN (PF < 240) has a zero '
                              'low byte', source)
        length = int(item['length_bits'])
        encoding = item['encoding']
        if encoding == 'j1939':
            codes = _J1939_FAMILY.get(length)
            if codes is None:
                raise ConfigError(f'{_P}length_bits[{i}]', f"{length} bits: encoding 'j1939' "
                                  'needs 2, 4, 8, 16 or 32', source)
        else:
            codes = 'SIGNED' if encoding == 'signed' else 'NONE'
        sig = Signal(None, name, int(item['start_bit']), length, float(item['scale']),
                     float(item['offset']), float(item['minimum']), float(item['maximum']),
                     item['units'], codes)
        groups.setdefault((pgn, sa), []).append(sig)
    defs = []
    for (pgn, sa), sigs in groups.items():
        length = max(8, max((s.end_bit + 7) // 8 for s in sigs))
        d = PgnDef(pgn, f'PROP_{pgn:04X}_{sa:02X}', 'proprietary (configured)', 6, 1.0, length,
                   tuple(sigs), source_address=sa)
        try:
            check_definition(d)
        except ValueError as err:
            raise ConfigError(_P + 'measurements', f'PGN {pgn:#x} SA {sa:#x}: {err}',
                              source) from None
        defs.append(d)
    return tuple(defs)


def load_j1939_config(files: Sequence[Union[str, 'PathLike[str]']] = ()) -> J1939Config:
    """Load the package defaults plus ``files`` (ROS params YAML) into a J1939Config."""
    from brake_monitor.settings.files import load_parameters
    params = load_parameters(files).for_node(NODE)
    return J1939Config.from_params(params, source=', '.join(str(f) for f in files) or None)
