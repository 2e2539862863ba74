# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Decode plans: a parameter group's signal table entries compiled for the decoder's hot path.

:func:`compile_group` turns one :class:`~brake_monitor.j1939.signals.PgnDef` into

- ``plan``: one tuple per signal with its shift, mask, raw limits (J1939-71 valid / error /
  not-available ranges, and the SPN's physical range) and scaling; read by the generic
  decoder (short frames) and the vectorised batch decoder;
- ``fast``: a function generated from the same tuples (straight-line Python, constants
  inlined) for payloads long enough for every signal: one ``int.from_bytes``, then per signal a
  shift, a mask, a range comparison and the value. The table stays the only source of signal
  facts; the generated text is derived from it, never written by hand.
"""

from typing import NamedTuple

from brake_monitor.j1939.signals import Signal


class DecodedValue(NamedTuple):
    """One decoded SPN value in the SPN's J1939 unit (``unit``), from one frame or message."""

    timestamp: float
    pgn: int
    source_address: int
    spn: object  # int, or None for a proprietary signal
    name: str
    value: float
    unit: str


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
    spn: object
    name: str
    unit: str
    counters: list
    sign_bits: int
    key: object


class CompiledGroup(NamedTuple):
    """One parameter group ready to decode: definition, plan, generated fast function."""

    definition: object
    plan: tuple
    fast: object  # fast(ts, sa, data, route) -> list[DecodedValue]
    needed_bytes: int


def compile_entry(s: Signal):
    """Return the :class:`PlanEntry` of one signal."""
    _, err_lo, err_hi, na_lo = s.raw_ranges()
    raw_lo, raw_hi = s.raw_limits()
    return PlanEntry(s.start_bit, (1 << s.length) - 1, s.end_bit, raw_lo, raw_hi, err_lo, err_hi,
                     na_lo, s.scale, s.offset, s.spn, s.name, s.unit, [0, 0, 0, 0],
                     s.length if s.codes == 'SIGNED' else 0, s.key)


def decode_generic(plan, ts, pgn, sa, data, route):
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


def _signal_source(i, e, pgn):
    """Return the generated lines for entry ``i`` (indented for the function body)."""
    lines = [f'    raw = (v >> {e.shift}) & {e.mask}' if e.shift else f'    raw = v & {e.mask}']
    if e.sign_bits:
        lines.append(f'    if raw >> {e.sign_bits - 1}:')
        lines.append(f'        raw -= {1 << e.sign_bits}')
    value = f'raw * {e.scale!r}' + (f' + {e.offset!r}' if e.offset else '')
    item = f'_new(_DV, (ts, {pgn}, sa, {e.spn!r}, {e.name!r}, {value}, {e.unit!r}))'
    signed_floor = -(1 << (e.sign_bits - 1)) if e.sign_bits else 0
    if e.raw_lo <= signed_floor and e.raw_hi >= (e.mask >> 1 if e.sign_bits else e.mask):
        lines.append(f'    append({item})')  # every raw value is valid
        return lines
    cond = f'raw <= {e.raw_hi}' if e.raw_lo <= signed_floor else \
        f'{e.raw_lo} <= raw <= {e.raw_hi}'
    lines.append(f'    if {cond}:')
    lines.append(f'        append({item})')
    if not e.sign_bits and e.na_lo <= e.mask:
        lines.append(f'    elif raw >= {e.na_lo}:')
        lines.append(f'        _c{i}[{NA}] += 1')
    if e.err_lo <= e.err_hi:
        lines.append(f'    elif {e.err_lo} <= raw <= {e.err_hi}:')
        lines.append(f'        _c{i}[{ERR}] += 1')
    lines.append('    else:')
    lines.append(f'        _c{i}[{INVALID}] += 1')
    return lines


def compile_group(definition):
    """Return the :class:`CompiledGroup` of one parameter group."""
    plan = tuple(compile_entry(s) for s in definition.signals)
    needed = max((e.end_bit + 7) // 8 for e in plan) if plan else 0
    pgn = definition.pgn
    body = ['def fast(ts, sa, data, route):',
            f'    if len(data) < {needed}:',
            f'        return _generic(_plan, ts, {pgn}, sa, data, route)',
            "    v = _from_bytes(data, 'little')",
            '    out = []',
            '    append = out.append']
    for i, e in enumerate(plan):
        body.extend(_signal_source(i, e, pgn))
    body.append('    return out')
    namespace = {'_generic': decode_generic, '_plan': plan, '_from_bytes': int.from_bytes,
                 '_new': tuple.__new__, '_DV': DecodedValue}
    for i, e in enumerate(plan):
        namespace[f'_c{i}'] = e.counters
    code = compile('\n'.join(body) + '\n', f'<j1939 plan {definition.acronym}>', 'exec')
    exec(code, namespace)  # noqa: S102 - text generated from the signal table above
    return CompiledGroup(definition, plan, namespace['fast'], needed)
