# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The J1939 signal table, as data: parameter groups, their SPNs, positions, scaling and codes.

Facts from J1939-71 as collected in ``../shared/j1939/signals.md`` (SAE J1939 Digital Annex,
2018). Positions are 0-based start bits, little-endian (Intel) byte order. The decoder, the
encoder and the DBC written for the benchmark are all generated from :data:`STANDARD_PGNS`;
proprietary groups (a thermocouple-to-CAN module on Proprietary B, PF 0xFF) come from
configuration (:mod:`brake_monitor.j1939.config`) and are :class:`PgnDef` objects like the rest.

Identifier layout (J1939-21): priority (3) | EDP (1) | DP (1) | PF (8) | PS (8) | SA (8).
"""

from dataclasses import dataclass
import math
from typing import Iterable, Optional, Union

PGN_TP_CM = 0xEC00  # J1939-21 transport protocol, connection management (BAM announce)
PGN_TP_DT = 0xEB00  # J1939-21 transport protocol, data transfer
GLOBAL_ADDRESS = 0xFF

# Code families (signals.md "Parameter ranges"): valid raw maximum, error range, N/A range.
#   A/B/C: 1/2/4-byte parameters; D: 2-bit state with 10 = error; E: 2-bit state with
#   10 = reserved (EBC5); M: 4-bit mode, 1111 = not available; NONE: every raw value valid.
CODE_FAMILIES = ('A', 'B', 'C', 'D', 'E', 'M', 'NONE', 'SIGNED')

#: A signal's key in stats and the encoder: its SPN, or its name for a proprietary signal.
SpnKey = Union[int, str]


@dataclass(frozen=True)
class Signal:
    """
    One parameter (SPN) of a parameter group.

    ``value = raw * scale + offset``; values outside ``[minimum, maximum]`` are never emitted.
    ``codes`` is a code family (see :data:`CODE_FAMILIES`). ``spn`` is None for proprietary
    signals, which are identified by ``name`` (the measurement name) alone.
    """

    spn: Optional[int]
    name: str
    start_bit: int
    length: int
    scale: float
    offset: float
    minimum: float
    maximum: float
    unit: str
    codes: str

    @property
    def key(self) -> SpnKey:
        """Return the SPN, or the name for a proprietary signal (stats and encoder keys)."""
        return self.spn if self.spn is not None else self.name

    @property
    def end_bit(self) -> int:
        """Return the first bit after this signal."""
        return self.start_bit + self.length

    def raw_ranges(self) -> tuple[int, int, int, int]:
        """
        Return ``(valid_max, error_lo, error_hi, na_lo)`` raw limits (J1939-71 Table 1).

        Raw values above ``valid_max`` are codes: error in ``[error_lo, error_hi]``, not
        available at or above ``na_lo``, anything else reserved / parameter-specific.
        An empty error range has ``error_lo > error_hi``.
        """
        full = (1 << self.length) - 1
        if self.codes in ('A', 'B', 'C'):
            low = (1 << (self.length - 8)) - 1  # the lower bytes, all ones
            return (0xFA << (self.length - 8)) | low, 0xFE << (self.length - 8), \
                (0xFE << (self.length - 8)) | low, 0xFF << (self.length - 8)
        if self.codes == 'D':
            return 1, 2, 2, 3
        if self.codes == 'E':
            return 1, 1, 0, 3
        if self.codes == 'M':
            return 14, 1, 0, 15
        return full, 1, 0, full + 1  # NONE / SIGNED: no codes

    def raw_limits(self) -> tuple[int, int]:
        """
        Return ``(raw_lo, raw_hi)``: the raw values that decode to a valid number.

        They lie below the code range and scale into ``[minimum, maximum]``; the ends are
        checked with the same float arithmetic the decoder uses, so a decoded value is never
        outside the range. SIGNED signals give two's-complement (negative) raw limits.
        """
        valid_max = self.raw_ranges()[0]
        signed = self.codes == 'SIGNED'
        floor_raw = -(1 << (self.length - 1)) if signed else 0
        ceil_raw = (1 << (self.length - 1)) - 1 if signed else valid_max
        a = (self.minimum - self.offset) / self.scale
        b = (self.maximum - self.offset) / self.scale
        lo, hi = (a, b) if self.scale > 0 else (b, a)
        lo = max(floor_raw, math.ceil(lo - 1e-6)) if math.isfinite(lo) else floor_raw
        hi = min(ceil_raw, math.floor(hi + 1e-6)) if math.isfinite(hi) else ceil_raw
        while lo <= hi and not self.minimum <= lo * self.scale + self.offset <= self.maximum:
            lo += 1
        while hi >= lo and not self.minimum <= hi * self.scale + self.offset <= self.maximum:
            hi -= 1
        return lo, hi

    @property
    def resolution(self) -> float:
        """Return the value of one raw step."""
        return abs(self.scale)


@dataclass(frozen=True)
class PgnDef:
    """
    One parameter group: PGN, acronym, default priority, nominal period, length, signals.

    ``length`` is the payload in bytes the encoder writes (more than 8: sent by BAM).
    ``source_address`` restricts a (proprietary) definition to one sender; None = any.
    """

    pgn: int
    acronym: str
    title: str
    priority: int
    period_s: float
    length: int
    signals: tuple[Signal, ...]
    source_address: Optional[int] = None

    @property
    def multipacket(self) -> bool:
        """Return True when the group needs the transport protocol (more than 8 bytes)."""
        return self.length > 8


def _s(spn: int, name: str, start_bit: int, length: int, scale: float, offset: float,
       minimum: float, maximum: float, unit: str, codes: str) -> Signal:
    return Signal(spn, name, start_bit, length, float(scale), float(offset), float(minimum),
                  float(maximum), unit, codes)


def _byte_max(length: int, scale: float, offset: float) -> float:
    """Return the top of the valid range of an A/B/C parameter (raw 0xFA, 0xFAFF...)."""
    return ((0xFA << (length - 8)) | ((1 << (length - 8)) - 1)) * scale + offset


_KMH = 1 / 256
_SPEED_MAX = _byte_max(16, _KMH, 0)           # 250.996 km/h
_TEMP_MAX = _byte_max(16, 0.03125, -273)       # 1734.97 degC

STANDARD_PGNS = (
    PgnDef(61444, 'EEC1', 'Electronic Engine Controller 1', 3, 0.02, 8, (
        _s(899, 'engine_torque_mode', 0, 4, 1, 0, 0, 14, 'mode', 'M'),
        _s(512, 'drivers_demand_engine_percent_torque', 8, 8, 1, -125, -125, 125, '%', 'A'),
        _s(513, 'actual_engine_percent_torque', 16, 8, 1, -125, -125, 125, '%', 'A'),
        _s(190, 'engine_speed', 24, 16, 0.125, 0, 0, 8031.875, 'rpm', 'B'),
    )),
    PgnDef(65265, 'CCVS1', 'Cruise Control/Vehicle Speed 1', 6, 0.1, 8, (
        _s(70, 'parking_brake_switch', 2, 2, 1, 0, 0, 1, 'state', 'D'),
        _s(84, 'wheel_based_vehicle_speed', 8, 16, _KMH, 0, 0, _SPEED_MAX, 'km/h', 'B'),
        _s(595, 'cruise_control_active', 24, 2, 1, 0, 0, 1, 'state', 'D'),
        _s(596, 'cruise_control_enable_switch', 26, 2, 1, 0, 0, 1, 'state', 'D'),
        _s(597, 'brake_switch', 28, 2, 1, 0, 0, 1, 'state', 'D'),
        _s(598, 'clutch_switch', 30, 2, 1, 0, 0, 1, 'state', 'D'),
    )),
    PgnDef(61445, 'ETC2', 'Electronic Transmission Controller 2', 6, 0.1, 8, (
        _s(524, 'selected_gear', 0, 8, 1, -125, -125, 125, 'gear', 'A'),
        _s(526, 'actual_gear_ratio', 8, 16, 0.001, 0, 0, 64.255, 'ratio', 'B'),
        _s(523, 'current_gear', 24, 8, 1, -125, -125, 125, 'gear', 'A'),
    )),
    PgnDef(61440, 'ERC1', 'Electronic Retarder Controller 1', 6, 0.1, 8, (
        _s(900, 'retarder_torque_mode', 0, 4, 1, 0, 0, 14, 'mode', 'M'),
        _s(520, 'actual_retarder_percent_torque', 8, 8, 1, -125, -125, 125, '%', 'A'),
        _s(1667, 'retarder_requesting_brake_light', 26, 2, 1, 0, 0, 1, 'state', 'D'),
        _s(1717, 'actual_maximum_available_retarder_percent_torque', 56, 8, 1, -125, -125,
           125, '%', 'A'),
    )),
    # EEC3: engine friction as the engine reports it (signals.md "Engine braking as the bus
    # reports it"); 250 ms, some engines 20 ms.
    PgnDef(65247, 'EEC3', 'Electronic Engine Controller 3', 6, 0.25, 8, (
        _s(514, 'nominal_friction_percent_torque', 0, 8, 1, -125, -125, 125, '%', 'A'),
        _s(515, 'engines_desired_operating_speed', 8, 16, 0.125, 0, 0, 8031.875, 'rpm', 'B'),
        _s(2978, 'estimated_engine_parasitic_losses_percent_torque', 32, 8, 1, -125, -125, 125,
           '%', 'A'),
    )),
    PgnDef(65249, 'RC', 'Retarder Configuration', 6, 5.0, 19, (
        _s(556, 'retarder_reference_torque', 128, 16, 1, 0, 0, 64255, 'N.m', 'B'),
    )),
    PgnDef(65251, 'EC1', 'Engine Configuration 1', 6, 5.0, 40, (
        _s(544, 'engine_reference_torque', 152, 16, 1, 0, 0, 64255, 'N.m', 'B'),
    )),
    PgnDef(61441, 'EBC1', 'Electronic Brake Controller 1', 6, 0.1, 8, (
        _s(1121, 'ebs_brake_switch', 6, 2, 1, 0, 0, 1, 'state', 'D'),
        _s(521, 'brake_pedal_position', 8, 8, 0.4, 0, 0, 100, '%', 'A'),
        _s(973, 'engine_retarder_selection', 32, 8, 0.4, 0, 0, 100, '%', 'A'),
    )),
    PgnDef(64964, 'EBC5', 'Electronic Brake Controller 5', 6, 0.1, 8, (
        _s(3839, 'brake_temperature_warning', 0, 2, 1, 0, 0, 1, 'state', 'E'),
        _s(2919, 'foundation_brake_use', 8, 2, 1, 0, 0, 1, 'state', 'E'),
    )),
    PgnDef(65267, 'VP', 'Vehicle Position', 6, 1.0, 8, (
        _s(584, 'latitude', 0, 32, 1e-7, -210, -210, _byte_max(32, 1e-7, -210), 'deg', 'C'),
        _s(585, 'longitude', 32, 32, 1e-7, -210, -210, _byte_max(32, 1e-7, -210), 'deg', 'C'),
    )),
    PgnDef(65256, 'VDS', 'Vehicle Direction/Speed', 6, 1.0, 8, (
        _s(165, 'compass_bearing', 0, 16, 1 / 128, 0, 0, _byte_max(16, 1 / 128, 0), 'deg',
           'B'),
        _s(517, 'navigation_based_vehicle_speed', 16, 16, _KMH, 0, 0, _SPEED_MAX, 'km/h', 'B'),
        _s(583, 'pitch', 32, 16, 1 / 128, -200, -200, _byte_max(16, 1 / 128, -200), 'deg', 'B'),
        _s(580, 'altitude', 48, 16, 0.125, -2500, -2500, 5531.875, 'm', 'B'),
    )),
    PgnDef(65269, 'AMB', 'Ambient Conditions', 6, 1.0, 8, (
        _s(108, 'barometric_pressure', 0, 8, 0.5, 0, 0, 125, 'kPa', 'A'),
        _s(171, 'ambient_air_temperature', 24, 16, 0.03125, -273, -273, _TEMP_MAX, 'degC', 'B'),
    )),
    PgnDef(65136, 'CVW', 'Combination Vehicle Weight', 6, 1.0, 8, (
        _s(1585, 'powered_vehicle_weight', 0, 16, 10, 0, 0, 642550, 'kg', 'B'),
        _s(1760, 'gross_combination_vehicle_weight', 16, 16, 10, 0, 0, 642550, 'kg', 'B'),
    )),
    PgnDef(65217, 'VDHR', 'High Resolution Vehicle Distance', 6, 1.0, 8, (
        _s(917, 'high_resolution_total_vehicle_distance', 0, 32, 5, 0, 0, 21055406075, 'm',
           'C'),
        _s(918, 'high_resolution_trip_distance', 32, 32, 5, 0, 0, 21055406075, 'm', 'C'),
    )),
    PgnDef(65132, 'TCO1', 'Tachograph', 3, 0.05, 8, (
        _s(1624, 'tachograph_vehicle_speed', 48, 16, _KMH, 0, 0, _SPEED_MAX, 'km/h', 'B'),
    )),
    PgnDef(65268, 'TIRE1', 'Tire Condition', 6, 10.0, 8, (
        _s(929, 'tire_location', 0, 8, 1, 0, 0, 250, 'location', 'A'),
        _s(242, 'tire_temperature', 16, 16, 0.03125, -273, -273, _TEMP_MAX, 'degC', 'B'),
    )),
)


def pgn_of(can_id: int) -> tuple[int, int, int, int]:
    """
    Return ``(pgn, source_address, destination_address, priority)`` of a 29-bit identifier.

    J1939-21: PF < 240 is PDU1 (PS is the destination; it is not part of the PGN); PF >= 240
    is PDU2 (PS is the group extension, the destination is global).
    """
    pf = (can_id >> 16) & 0xFF
    if pf < 240:
        return (can_id >> 8) & 0x3FF00, can_id & 0xFF, (can_id >> 8) & 0xFF, \
            (can_id >> 26) & 7
    return (can_id >> 8) & 0x3FFFF, can_id & 0xFF, GLOBAL_ADDRESS, (can_id >> 26) & 7


def make_id(pgn: int, source_address: int, priority: int = 6,
            destination: int = GLOBAL_ADDRESS) -> int:
    """Return the 29-bit identifier for ``pgn`` sent by ``source_address`` (J1939-21)."""
    if not 0 <= pgn <= 0x3FFFF or not 0 <= source_address <= 0xFF or not 0 <= priority <= 7:
        raise ValueError(f'bad J1939 identifier fields pgn={pgn:#x} sa={source_address} '
                         f'priority={priority}')
    if (pgn >> 8) & 0xFF < 240:
        pgn = (pgn & 0x3FF00) | (destination & 0xFF)
    return (priority << 26) | (pgn << 8) | source_address


class SignalTable:
    """
    The parameter groups the decoder knows: the standard table plus configured extras.

    Standard groups match any source address; a definition with ``source_address`` set
    (proprietary) matches that sender only and takes precedence.
    """

    def __init__(self, pgns: Iterable[PgnDef] = STANDARD_PGNS,
                 extra: Iterable[PgnDef] = ()) -> None:
        self.by_pgn: dict[int, PgnDef] = {}
        self.by_pgn_sa: dict[tuple[int, int], PgnDef] = {}
        for d in pgns:
            self._add(d)
        for d in extra:
            self._add(d)

    def _add(self, d: PgnDef) -> None:
        if d.source_address is None:
            if d.pgn in self.by_pgn:
                raise ValueError(f'PGN {d.pgn:#x} defined twice')
            self.by_pgn[d.pgn] = d
        else:
            key = (d.pgn, d.source_address)
            if key in self.by_pgn_sa:
                raise ValueError(f'PGN {d.pgn:#x} from SA {d.source_address:#x} defined twice')
            self.by_pgn_sa[key] = d

    def lookup(self, pgn: int, source_address: int) -> Optional[PgnDef]:
        """Return the definition for ``pgn`` from ``source_address``, or None."""
        d = self.by_pgn_sa.get((pgn, source_address))
        return d if d is not None else self.by_pgn.get(pgn)

    def definitions(self) -> list[PgnDef]:
        """Return every definition: standard ones first, then source-specific ones."""
        return list(self.by_pgn.values()) + list(self.by_pgn_sa.values())

    def find(self, pgn: int, source_address: Optional[int] = None) -> PgnDef:
        """Return the definition the encoder uses for ``pgn`` (and ``source_address``)."""
        d = None
        if source_address is not None:
            d = self.by_pgn_sa.get((pgn, source_address))
        if d is None:
            d = self.by_pgn.get(pgn)
        if d is None:
            matches = [v for (p, _), v in self.by_pgn_sa.items() if p == pgn]
            if len(matches) == 1:
                d = matches[0]
        if d is None:
            raise KeyError(f'PGN {pgn:#x} is not in the signal table')
        return d

    def signals(self) -> list[tuple[PgnDef, Signal]]:
        """Return ``(pgn_def, signal)`` for every signal."""
        return [(d, s) for d in self.definitions() for s in d.signals]


def check_definition(d: PgnDef) -> None:
    """Raise ValueError when a definition's signals overlap or do not fit its length."""
    used = 0
    for s in d.signals:
        if s.length < 1 or s.start_bit < 0 or s.end_bit > d.length * 8:
            raise ValueError(f'{s.name}: bits {s.start_bit}..{s.end_bit - 1} do not fit '
                             f'{d.length} bytes')
        mask = ((1 << s.length) - 1) << s.start_bit
        if used & mask:
            raise ValueError(f'{s.name}: overlaps another signal of PGN {d.pgn:#x}')
        used |= mask
        if s.codes not in CODE_FAMILIES:
            raise ValueError(f'{s.name}: unknown code family {s.codes!r}')
        if s.codes in ('A', 'B', 'C') and s.length not in (8, 16, 32):
            raise ValueError(f'{s.name}: J1939 codes need 8, 16 or 32 bits')
        if s.codes in ('D', 'E') and s.length != 2 or s.codes == 'M' and s.length != 4:
            raise ValueError(f'{s.name}: code family {s.codes} needs '
                             f'{4 if s.codes == "M" else 2} bits')
        if not (math.isfinite(s.scale) and s.scale != 0 and math.isfinite(s.offset)):
            raise ValueError(f'{s.name}: scale must be finite and non-zero')
        if not s.minimum <= s.maximum:
            raise ValueError(f'{s.name}: minimum above maximum')


for _d in STANDARD_PGNS:
    check_definition(_d)


# -- Text parameters (not in the numeric table: no scaling, no Measurement) ------------------
#: VI, Vehicle Identification (J1939-71 PGN 65260, 0xFEEC): SPN 237 VIN, ASCII, variable
#: length up to 200 bytes, '*'-delimited; sent on request (PGN 59904), by BAM when longer than
#: 8 bytes (a 17-character ISO 3779 VIN and its '*' are 18 bytes, 3 TP.DT packets).
PGN_VI = 0xFEEC
SPN_VIN = 237
VI_PRIORITY = 6  # J1939-71 default priority of VI
VIN_MAX_BYTES = 200
TEXT_DELIMITER = b'*'
