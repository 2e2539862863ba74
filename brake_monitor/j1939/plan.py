# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Decode plans: a parameter group's signal table entries compiled for the decoder's hot path.

:func:`compile_group` turns one :class:`~brake_monitor.j1939.signals.PgnDef` into

- ``plan``: one tuple per signal with its shift, mask, raw limits (J1939-71 valid / error /
  not-available ranges, and the SPN's physical range) and scaling; read by the generic
  decoder (short frames) and the vectorised batch decoder;
- ``fast``: a function generated from the same tuples (straight-line Python, constants
  inlined) for payloads long enough for every signal: one ``struct`` unpack of the payload's
  byte-aligned fields (``int.from_bytes`` for signals spanning bytes unaligned), a shift and a
  mask per signal, then one combined range test: when every signal is valid (the usual frame)
  the result is a single list display, otherwise each signal is checked and its code counted.

:func:`compile_measure` generates the same decoding fused with the SI measurement layer (source
selection, unit factor) for ``J1939Ingest.feed``. The table stays the only source of signal
facts; the generated text is derived from it, never written by hand.
"""

import struct
from typing import Any, Callable, Mapping, NamedTuple, Optional

from brake_monitor.j1939.signals import PgnDef, Signal, SpnKey
from brake_monitor.measurement import Measurement

#: The decoder's per-identifier state: ``[count, fast, pgn, sa, kind, malformed, da, group,
#: measure]`` (:meth:`~brake_monitor.j1939.decoder.J1939Decoder._route`).
Route = list[Any]
#: The source-selection state of one measurement: ``[selected SA, {sa: last valid ts},
#: preferred SA, timeout, emitted, dropped, switches]`` (``MeasurementMapper``).
SourceState = list[Any]
#: ``(measurement name, factor, state)`` of one signal, by signal name.
Target = tuple[str, float, SourceState]


class DecodedValue(NamedTuple):
    """One decoded SPN value in the SPN's J1939 unit (``unit``), from one frame or message."""

    timestamp: float
    pgn: int
    source_address: int
    spn: Optional[int]  # None for a proprietary signal
    name: str
    value: float
    unit: str


#: A generated decoder: ``fast(ts, sa, data, route) -> [DecodedValue]`` of one group.
DecodeFn = Callable[[float, int, bytes, Route], list[DecodedValue]]
#: A generated fused decoder: ``measure(ts, sa, data, route) -> [Measurement]``.
MeasureFn = Callable[[float, int, bytes, Route], list[Measurement]]
#: The mapper's source switch rule ``switch(state, sa, ts) -> use it``.
SwitchFn = Callable[[SourceState, int, float], bool]
#: The mapper's ``convert``: DecodedValues -> Measurements.
ConvertFn = Callable[[list[DecodedValue]], list[Measurement]]


NA, ERR, INVALID, TRUNCATED = range(4)  # indices of a signal's counters


class PlanEntry(NamedTuple):
    """A signal compiled for decoding; ``counters``: not available, error, invalid, truncated."""

    shift: int
    mask: int
    end_bit: int
    raw_lo: int
    raw_hi: int
    err_lo: int
    err_hi: int
    na_lo: int
    scale: float
    offset: float
    spn: Optional[int]
    name: str
    unit: str
    counters: list[int]
    sign_bits: int
    key: SpnKey


class CompiledGroup(NamedTuple):
    """One parameter group ready to decode: definition, plan, generated fast function."""

    definition: PgnDef
    plan: tuple[PlanEntry, ...]
    fast: DecodeFn
    needed_bytes: int


def compile_entry(s: Signal) -> PlanEntry:
    """Return the :class:`PlanEntry` of one signal."""
    _, err_lo, err_hi, na_lo = s.raw_ranges()
    raw_lo, raw_hi = s.raw_limits()
    return PlanEntry(s.start_bit, (1 << s.length) - 1, s.end_bit, raw_lo, raw_hi, err_lo, err_hi,
                     na_lo, s.scale, s.offset, s.spn, s.name, s.unit, [0, 0, 0, 0],
                     s.length if s.codes == 'SIGNED' else 0, s.key)


def decode_generic(plan: tuple[PlanEntry, ...], ts: float, pgn: int, sa: int, data: bytes,
                   route: Route) -> list[DecodedValue]:
    """
    Decode ``data`` with ``plan`` whatever its length; count missing SPNs; return the values.

    SPNs beyond the end of ``data`` are counted as truncated and the frame as malformed
    (``route[5]``).
    """
    n_bits = len(data) << 3
    v = int.from_bytes(data, 'little')
    out = []
    truncated = False
    for e in plan:
        cnt = e.counters
        if e.end_bit > n_bits:
            cnt[TRUNCATED] += 1
            truncated = True
            continue
        raw = (v >> e.shift) & e.mask
        if e.sign_bits and raw >> (e.sign_bits - 1):
            raw -= 1 << e.sign_bits
        if e.raw_lo <= raw <= e.raw_hi:
            out.append(DecodedValue(ts, pgn, sa, e.spn, e.name, raw * e.scale + e.offset,
                                    e.unit))
        elif raw >= e.na_lo:
            cnt[NA] += 1
        elif e.err_lo <= raw <= e.err_hi:
            cnt[ERR] += 1
        else:
            cnt[INVALID] += 1
    if truncated:
        route[5] += 1
    return out


_FIELD_CODES = {1: 'B', 2: 'H', 4: 'I', 8: 'Q'}


def _fields(plan: tuple[PlanEntry, ...],
            needed: int) -> tuple[str, list[int], list[tuple[Optional[str], int]], bool]:
    """
    Return ``(struct format, field bytes, field of each entry, uses_int)`` for a payload.

    A byte-aligned 8/16/32/64-bit signal is a struct field of its own; a signal inside one byte
    shares that byte's field; anything else (spanning bytes unaligned) reads a shift of the
    whole payload as one int (``uses_int``). Entry field: ``(name, shift)``.
    """
    starts: dict[int, int] = {}  # first byte -> number of bytes
    where: list[tuple[Optional[int], int]] = []
    for e in plan:
        b0, b1 = e.shift // 8, (e.end_bit - 1) // 8
        n_bits = e.end_bit - e.shift
        if e.shift % 8 == 0 and n_bits in (8, 16, 32, 64):
            starts[b0] = n_bits // 8
            where.append((b0, 0))
        elif b0 == b1:
            starts.setdefault(b0, 1)
            where.append((b0, e.shift % 8))
        else:
            where.append((None, e.shift))
    fmt = ['<']
    b = 0
    while b < needed:
        if b in starts:
            fmt.append(_FIELD_CODES[starts[b]])
            b += starts[b]
        else:
            fmt.append('x')
            b += 1
    names = [(None if b0 is None else f'f{b0}', shift) for b0, shift in where]
    return ''.join(fmt), sorted(starts), names, any(b0 is None for b0, _ in where)


def _raw_lines(plan: tuple[PlanEntry, ...], needed: int) -> tuple[Optional[str], list[str]]:
    """Return the lines that set ``r0``, ``r1``, ... (the raw value of each entry)."""
    fmt, field_bytes, where, uses_int = _fields(plan, needed)
    lines = []
    if field_bytes:
        targets = ', '.join(f'f{b}' for b in field_bytes)
        lines.append(f'    {targets}{"," if len(field_bytes) == 1 else ""} = _unpack(data)')
    if uses_int:
        lines.append("    v = _from_bytes(data, 'little')")
    for i, (e, (field, shift)) in enumerate(zip(plan, where)):
        src = field if field is not None else 'v'
        full = field is not None and shift == 0 and e.mask == (1 << (8 * _width(e))) - 1
        if full:
            lines.append(f'    r{i} = {src}')
        elif shift:
            lines.append(f'    r{i} = ({src} >> {shift}) & {e.mask}')
        else:
            lines.append(f'    r{i} = {src} & {e.mask}')
        if e.sign_bits:
            lines.append(f'    if r{i} >> {e.sign_bits - 1}:')
            lines.append(f'        r{i} -= {1 << e.sign_bits}')
    return fmt if field_bytes else None, lines


def _width(e: PlanEntry) -> int:
    """Return the bytes of an entry that is a whole struct field (1, 2, 4 or 8)."""
    return (e.end_bit - e.shift) // 8


def _valid_condition(i: int, e: PlanEntry) -> str:
    """Return the test that raw ``r{i}`` decodes to a valid value ('' = always valid)."""
    signed_floor = -(1 << (e.sign_bits - 1)) if e.sign_bits else 0
    top = e.mask >> 1 if e.sign_bits else e.mask
    if e.raw_lo > e.raw_hi:
        return 'False'
    if e.raw_lo <= signed_floor and e.raw_hi >= top:
        return ''
    if e.raw_lo <= signed_floor:
        return f'r{i} <= {e.raw_hi}'
    return f'{e.raw_lo} <= r{i} <= {e.raw_hi}'


def _value(i: int, e: PlanEntry) -> str:
    """Return the expression of entry ``i``'s value in its J1939 unit."""
    return f'r{i} * {e.scale!r}' + (f' + {e.offset!r}' if e.offset else '')


def _count_lines(i: int, e: PlanEntry, indent: int) -> list[str]:
    """Return the elif/else lines that count a code or an invalid raw value of entry ``i``."""
    pad = ' ' * indent
    lines = []
    if not e.sign_bits and e.na_lo <= e.mask:
        lines.append(f'{pad}elif r{i} >= {e.na_lo}:')
        lines.append(f'{pad}    _c{i}[{NA}] += 1')
    if e.err_lo == e.err_hi:
        lines.append(f'{pad}elif r{i} == {e.err_lo}:')
        lines.append(f'{pad}    _c{i}[{ERR}] += 1')
    elif e.err_lo < e.err_hi:
        lines.append(f'{pad}elif {e.err_lo} <= r{i} <= {e.err_hi}:')
        lines.append(f'{pad}    _c{i}[{ERR}] += 1')
    lines.append(f'{pad}else:')
    lines.append(f'{pad}    _c{i}[{INVALID}] += 1')
    return lines


def _checked(i: int, e: PlanEntry, emit: list[str]) -> list[str]:
    """Return the lines of entry ``i``: range check, ``emit`` (lines) when valid, counters."""
    cond = _valid_condition(i, e)
    if cond == '':
        return ['    ' + line for line in emit]
    return [f'    if {cond}:'] + ['        ' + line for line in emit] + _count_lines(i, e, 4)


def _function(name: str, plan: tuple[PlanEntry, ...], pgn: int, needed: int,
              emit: Callable[[int, PlanEntry], Optional[list[str]]], fallback: str,
              namespace: dict[str, Any], label: str) -> Callable[..., Any]:
    """
    Generate ``name(ts, sa, data, route)`` for ``plan`` and return it.

    ``emit(i, e)``: the lines run for a valid entry (None: nothing to emit). When every entry
    is valid (the usual frame) one combined test leads to ``fast_return`` (a list display);
    otherwise each entry is checked and counted on its own. Short payloads go to ``fallback``.
    """
    fmt, raw = _raw_lines(plan, needed)
    body = [f'def {name}(ts, sa, data, route):',
            f'    if len(data) < {needed}:',
            f'        return {fallback}(_plan, ts, {pgn}, sa, data, route)']
    body += raw
    conds = [c for c in (_valid_condition(i, e) for i, e in enumerate(plan)) if c]
    items = [(i, e, emit(i, e)) for i, e in enumerate(plan)]
    direct = all(lines is None or lines[0].startswith('append(') and len(lines) == 1
                 for _, _, lines in items)
    if direct:  # the values go straight into the result: one list display when all are valid
        shown = ', '.join(lines[0][len('append('):-1] for _, _, lines in items if lines)
        if conds:
            body.append(f'    if {" and ".join(conds)}:')
            body.append(f'        return [{shown}]')
        else:
            body.append(f'    return [{shown}]')
    if conds or not direct:
        body += ['    out = []', '    append = out.append']
        for i, e, lines in items:
            if lines is None:
                cond = _valid_condition(i, e)
                if cond:  # nothing to emit: count the codes only
                    body += [f'    if {cond}:', '        pass'] + _count_lines(i, e, 4)
            else:
                body += _checked(i, e, lines)
        body.append('    return out')
    namespace.update({'_plan': plan, '_from_bytes': int.from_bytes, '_new': tuple.__new__})
    if fmt is not None:
        namespace['_unpack'] = struct.Struct(fmt).unpack_from
    for i, e in enumerate(plan):
        namespace[f'_c{i}'] = e.counters
    code = compile('\n'.join(body) + '\n', f'<j1939 {label}>', 'exec')
    exec(code, namespace)  # noqa: S102 - text generated from the signal table
    return namespace[name]


def compile_group(definition: PgnDef) -> CompiledGroup:
    """Return the :class:`CompiledGroup` of one parameter group."""
    plan = tuple(compile_entry(s) for s in definition.signals)
    needed = max((e.end_bit + 7) // 8 for e in plan) if plan else 0
    pgn = definition.pgn

    def emit(i: int, e: PlanEntry) -> list[str]:
        return [f'append(_new(_DV, (ts, {pgn}, sa, {e.spn!r}, {e.name!r}, {_value(i, e)}, '
                f'{e.unit!r})))']

    def generate() -> DecodeFn:
        namespace: dict[str, Any] = {'_generic': decode_generic, '_DV': DecodedValue}
        return _function('fast', plan, pgn, needed, emit, '_generic', namespace,
                         f'plan {definition.acronym}')
    return CompiledGroup(definition, plan, _lazy(generate), needed)


def _lazy(generate: Callable[[], DecodeFn]) -> DecodeFn:
    """
    Return a stand-in for the function ``generate()`` makes, generated on its first call.

    Generating (``compile`` of the text) is most of a decoder's start-up, and a log holds a
    few of the table's groups (``brake-monitor decode``; the batch decoder reads the plan,
    not the function). The stand-in puts the real function into the route it is called with
    (``route[1]``, where the decoder keeps it), so later frames call it directly.
    """
    real: list[DecodeFn] = []

    def fast(ts: float, sa: int, data: bytes, route: Route) -> list[DecodedValue]:
        if not real:
            real.append(generate())
        if route is not None and len(route) > 1 and route[1] is fast:
            route[1] = real[0]
        return real[0](ts, sa, data, route)
    return fast


def compile_measure(group: CompiledGroup, targets: Mapping[str, Target],
                    measurement: type[Measurement], switch: SwitchFn,
                    convert: ConvertFn) -> MeasureFn:
    """
    Return ``measure(ts, sa, data, route) -> [Measurement]`` for a compiled group.

    Decoding, checks and counters exactly as ``group.fast``; then, per signal with a target
    ``(measurement name, factor, state)`` in ``targets`` (by signal name), the source selection
    of :class:`~brake_monitor.j1939.ingest.MeasurementMapper` (``switch`` is its
    ``_switch``) and ``measurement(ts, name, value * factor, sa)``, without DecodedValues in
    between. Short payloads: ``convert(group.fast(...))``.
    """
    d = group.definition
    namespace: dict[str, Any] = {'_M': measurement, '_sw': switch}
    for i, e in enumerate(group.plan):
        target = targets.get(e.name)
        if target is not None:
            namespace[f'_s{i}'] = target[2]

    def emit(i: int, e: PlanEntry) -> Optional[list[str]]:
        target = targets.get(e.name)
        if target is None:
            return None
        name, factor, _ = target
        return [f'if sa == _s{i}[0] or _sw(_s{i}, sa, ts):',
                f'    _s{i}[1][sa] = ts',
                f'    _s{i}[4] += 1',
                f'    append(_new(_M, (ts, {name!r}, ({_value(i, e)}) * {factor!r}, sa)))']

    def slow(plan: tuple[PlanEntry, ...], ts: float, pgn: int, sa: int, data: bytes,
             route: Route) -> list[Measurement]:
        values: list[Any] = decode_generic(plan, ts, pgn, sa, data, route)  # [] passes as is
        return convert(values) if values else values
    namespace['_slow'] = slow
    return _function('measure', group.plan, d.pgn, group.needed_bytes, emit, '_slow',
                     namespace, f'measure {d.acronym}')
