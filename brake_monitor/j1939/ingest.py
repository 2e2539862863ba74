# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Decoded J1939 values -> named SI :class:`Measurement` s, one source address per measurement.

The names are those of :mod:`brake_monitor.measurement`. Units: km/h -> m/s,
rpm -> rad/s, % -> fraction, kPa -> Pa, deg -> rad for pitch and bearing; latitude and
longitude stay in degrees, temperatures in deg C; states are 0.0 / 1.0, gears whole numbers.

Source selection: several controllers send the same group (CCVS from SA 0x00, 0x17, 0x21,
0x31 on one truck). Per measurement one source is used at a time: the preferred address
(configurable) whenever it delivers valid values; otherwise the source in use stays in use
until it has been silent (no valid value) for ``max(fallback_after_s, fallback_periods x the
group's nominal period)``, and only then another one takes over.

:class:`J1939Ingest` is the single object both the ``can_ingest`` node and offline replay use:
``ingest.feed(frame) -> list[Measurement]`` (decoding and selection fused in generated code),
or for a whole bag ``ingest.feed_arrays(chunk) -> MeasurementBatch`` per chunk of
``BagFrameReader.read_arrays()`` (numpy; the same Measurements in the same order).
"""

from __future__ import annotations

import gc
import math
from typing import Iterable, Iterator, Optional, TYPE_CHECKING, Union

from brake_monitor.j1939.config import J1939Config
from brake_monitor.j1939.decoder import DecoderStats, J1939Decoder
from brake_monitor.j1939.identification import VehicleIdentification
from brake_monitor.j1939.plan import DecodedValue, SourceState, Target
from brake_monitor.j1939.signals import SignalTable
from brake_monitor.measurement import Measurement, MEASUREMENT_NAMES
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.frames import CanFrame, FrameArrays
    from brake_monitor.j1939.batch import DecodedBatch

#: One signal column's part of a MeasurementBatch: ``(frame index, rank, timestamp, value,
#: source address, name code)``.
_Part = tuple[NDArray[np.int64], int, NDArray[np.float64], NDArray[np.float64],
              NDArray[np.int64], int]

_KMH = 1 / 3.6
_DEG = math.pi / 180.0

# SPN -> (measurement name, factor): SI value = J1939 value * factor.
SPN_MEASUREMENTS = {
    84: ('wheel_speed_mps', _KMH),
    517: ('nav_speed_mps', _KMH),
    1624: ('tacho_speed_mps', _KMH),
    190: ('engine_speed_rad_s', 2 * math.pi / 60.0),
    512: ('driver_demand_torque_fraction', 0.01),
    513: ('actual_engine_torque_fraction', 0.01),
    514: ('nominal_friction_torque_fraction', 0.01),  # EEC3, of SPN 544
    2978: ('engine_parasitic_loss_fraction', 0.01),  # EEC3, of SPN 544
    544: ('engine_reference_torque_nm', 1.0),
    520: ('retarder_torque_fraction', 0.01),
    556: ('retarder_reference_torque_nm', 1.0),
    524: ('selected_gear', 1.0),
    523: ('current_gear', 1.0),
    526: ('gear_ratio', 1.0),
    597: ('brake_switch', 1.0),
    1121: ('ebs_brake_switch', 1.0),
    521: ('brake_pedal_fraction', 0.01),
    2919: ('foundation_brake_in_use', 1.0),
    3839: ('brake_temperature_warning', 1.0),
    70: ('parking_brake', 1.0),
    598: ('clutch_switch', 1.0),
    584: ('latitude_deg', 1.0),
    585: ('longitude_deg', 1.0),
    580: ('altitude_m', 1.0),
    583: ('pitch_rad', _DEG),
    165: ('compass_bearing_rad', _DEG),
    171: ('ambient_temperature_c', 1.0),
    108: ('barometric_pressure_pa', 1000.0),
    1760: ('gross_combination_weight_kg', 1.0),
    1585: ('powered_vehicle_weight_kg', 1.0),
    917: ('total_distance_m', 1.0),
    242: ('tire_temperature_c', 1.0),
}
assert [n for n, _ in SPN_MEASUREMENTS.values()] == list(MEASUREMENT_NAMES)


class MeasurementMapper:
    """
    Turn DecodedValues into Measurements, selecting one source address per measurement.

    ``stats()`` gives per measurement: the source in use, values emitted and values dropped
    because another source was in use, and how often the source changed.
    """

    def __init__(self, config: Optional[J1939Config] = None,
                 table: Optional[SignalTable] = None) -> None:
        self.config = config if config is not None else J1939Config()
        table = table if table is not None else self.config.table()
        self._map: dict[str, Target] = {}  # signal name -> (measurement name, factor, state)
        for d in table.definitions():
            for s in d.signals:
                if s.spn is None:
                    self._map[s.name] = self._entry(s.name, 1.0, d.period_s)
                elif s.spn in SPN_MEASUREMENTS:
                    name, factor = SPN_MEASUREMENTS[s.spn]
                    self._map[s.name] = self._entry(name, factor, d.period_s)

    def _entry(self, name: str, factor: float, period_s: float) -> Target:
        cfg = self.config
        timeout = max(cfg.fallback_after_s, cfg.fallback_periods * period_s)
        # state: [selected SA, {sa: last valid ts}, preferred SA, timeout, emitted, dropped,
        #         switches]
        return (name, factor, [None, {}, cfg.preferred_sources.get(name), timeout, 0, 0, 0])

    def convert(self, values: Iterable[DecodedValue]) -> list[Measurement]:
        """Return the Measurements for ``values`` (DecodedValues) from the selected sources."""
        out: list[Measurement] = []
        append = out.append
        get = self._map.get
        new = tuple.__new__
        for dv in values:
            entry = get(dv[4])  # by signal name (unique in the table)
            if entry is None:
                continue
            name, factor, st = entry
            sa = dv[2]
            ts = dv[0]
            if sa != st[0] and not self._switch(st, sa, ts):
                continue
            st[1][sa] = ts
            st[4] += 1
            append(new(Measurement, (ts, name, dv[5] * factor, sa)))
        return out

    @staticmethod
    def _switch(st: SourceState, sa: int, ts: float) -> bool:
        """Value from ``sa``, not the source in use: return True (and switch) to use it."""
        sel = st[0]
        if sa != st[2] and sel is not None and ts - st[1][sel] <= st[3]:
            st[1][sa] = ts  # another source is in use and not silent: drop this value
            st[5] += 1
            return False
        st[0] = sa  # the preferred source, the first source, or the one in use fell silent
        if sel is not None:
            st[6] += 1
        return True

    def targets(self) -> dict[str, Target]:
        """Return ``{signal name: (measurement name, factor, state)}`` (the live state)."""
        return self._map

    def convert_batch(self, batch: DecodedBatch) -> MeasurementBatch:
        """
        Return the :class:`MeasurementBatch` of a :class:`~.batch.DecodedBatch`.

        The same Measurements, in the same order, and the same source-selection state after
        it, as :meth:`convert` of the batch's values frame by frame; the selection runs per
        signal column with numpy (one pass per source switch).
        """
        parts: list[_Part] = []
        names: list[str] = []
        for rank, col in enumerate(batch.columns.values()):
            entry = self._map.get(col.name)
            if entry is None:
                continue
            name, factor, st = entry
            accept = _select(st, col.timestamp, col.source_address)
            idx, ts, sa, value = col.index, col.timestamp, col.source_address, col.value
            if accept is not None:
                idx, ts, sa, value = idx[accept], ts[accept], sa[accept], value[accept]
            if idx.size:
                parts.append((idx, rank, ts, value * factor, sa, len(names)))
                names.append(name)
        return MeasurementBatch.merge(parts, tuple(names), len(batch.columns))

    def stats(self) -> dict[str, dict[str, int]]:
        """Return ``{name: {'source', 'emitted', 'dropped', 'switches'}}`` for used names."""
        out: dict[str, dict[str, int]] = {}
        for name, _, st in self._map.values():
            if st[4] or st[5]:
                out[name] = {'source': st[0], 'emitted': st[4], 'dropped': st[5],
                             'switches': st[6]}
        return out

    def selected_source(self, name: str) -> Optional[int]:
        """Return the source address currently used for measurement ``name`` (or None)."""
        for n, _, st in self._map.values():
            if n == name:
                return st[0]
        return None


_MAX_PASSES = 16  # source switches in one column handled with numpy; more: value by value


def _select(st: SourceState, ts: NDArray[np.float64],
            sa: NDArray[np.int64]) -> Optional[NDArray[np.bool_]]:
    """
    Run the source selection over one column (frame order); return the accepted mask.

    None means every value is accepted. ``st`` is the mapper state of the measurement
    (updated as :meth:`MeasurementMapper.convert` would update it value by value).
    """
    n = ts.size
    sel, last, preferred, timeout = st[0], st[1], st[2], st[3]
    lo, hi = int(sa.min()), int(sa.max())
    if lo == hi and (sel == lo or sel is None):  # one sender, the one in use (or the first)
        if sel is None:
            st[0] = lo
        last[lo] = float(ts[-1])
        st[4] += n
        return None
    accept = np.zeros(n, dtype=bool)
    positions = np.arange(n)
    i = switches = 0
    while i < n:
        if sel is None:  # the first value ever: taken, no switch
            sel = int(sa[i])
            accept[i] = True
            i += 1
            continue
        if switches >= _MAX_PASSES:
            return _select_one_by_one(st, ts, sa)
        mine = sa == sel
        prev = np.maximum.accumulate(np.where(mine, positions, -1))
        last_sel = np.where(prev >= 0, ts[prev], last.get(sel, -np.inf))
        switch = ~mine & ~(ts - last_sel <= timeout)
        if preferred is not None:
            switch |= ~mine & (sa == preferred)
        hits = np.flatnonzero(switch[i:])
        j = i + int(hits[0]) if hits.size else n
        accept[i:j] = mine[i:j]
        if j == n:
            break
        accept[j] = True
        switches += 1
        sel = int(sa[j])
        i = j + 1
    n_accept = int(np.count_nonzero(accept))
    st[0] = sel
    st[4] += n_accept
    st[5] += n - n_accept
    st[6] += switches
    senders, first_from_end = np.unique(sa[::-1], return_index=True)
    for s_, k in zip(senders.tolist(), (n - 1 - first_from_end).tolist()):
        last[s_] = float(ts[k])
    return accept


def _select_one_by_one(st: SourceState, ts: NDArray[np.float64],
                       sa: NDArray[np.int64]) -> NDArray[np.bool_]:
    """Value-by-value selection (many source switches); the same rule as ``convert``."""
    accept = np.zeros(ts.size, dtype=bool)
    switch = MeasurementMapper._switch
    for k, (t, a) in enumerate(zip(ts.tolist(), sa.tolist())):
        if a != st[0] and not switch(st, a, t):
            continue
        st[1][a] = t
        st[4] += 1
        accept[k] = True
    return accept


class MeasurementBatch:
    """
    Measurements as columns, in the order :meth:`J1939Ingest.feed` frame by frame gives them.

    ``frame_index`` (position of the carrying frame in the decoded batch), ``timestamp``,
    ``value``, ``source_address`` and ``name_code`` (index into ``names``) are numpy arrays;
    iterating yields :class:`Measurement` objects; :meth:`column` gives one measurement's
    arrays.
    """

    def __init__(self, frame_index: NDArray[np.int64], timestamp: NDArray[np.float64],
                 value: NDArray[np.float64], source_address: NDArray[np.int64],
                 name_code: NDArray[np.int16], names: tuple[str, ...]) -> None:
        self.frame_index = frame_index
        self.timestamp = timestamp
        self.value = value
        self.source_address = source_address
        self.name_code = name_code
        self.names = names

    @classmethod
    def merge(cls, parts: list[_Part], names: tuple[str, ...],
              n_ranks: int) -> MeasurementBatch:
        """Merge per-column parts ``(index, rank, ts, value, sa, code)`` into frame order."""
        if not parts:
            empty = np.zeros(0)
            return cls(empty.astype(np.int64), empty, empty, empty.astype(np.int64),
                       empty.astype(np.int16), names)
        idx = np.concatenate([p[0] for p in parts])
        key = idx * n_ranks + np.concatenate([np.full(p[0].size, p[1], np.int64)
                                              for p in parts])
        order = np.argsort(key, kind='stable')  # merges the sorted runs of the columns
        code = np.concatenate([np.full(p[0].size, p[5], np.int16) for p in parts])
        return cls(idx[order], np.concatenate([p[2] for p in parts])[order],
                   np.concatenate([p[3] for p in parts])[order],
                   np.concatenate([p[4] for p in parts])[order], code[order], names)

    def __len__(self) -> int:
        """Return the number of measurements."""
        return self.timestamp.size

    def __iter__(self) -> Iterator[Measurement]:
        """Yield the Measurements in order."""
        return iter(self.to_list())

    def to_list(self) -> list[Measurement]:
        """
        Return the Measurements in order (what ``feed`` would have returned, joined).

        The cyclic garbage collector is paused while the (acyclic) tuples are made: with many
        objects alive, its passes over them would otherwise take most of the time.
        """
        names = np.array(self.names, dtype=object)[self.name_code].tolist() \
            if self.names else []
        new = tuple.__new__
        enabled = gc.isenabled()
        gc.disable()
        try:
            return [new(Measurement, m) for m in zip(self.timestamp.tolist(), names,
                                                     self.value.tolist(),
                                                     self.source_address.tolist())]
        finally:
            if enabled:
                gc.enable()

    def column(self, name: str) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                         NDArray[np.int64]]:
        """Return ``(timestamp, value, source_address)`` arrays of measurement ``name``."""
        if name not in self.names:
            empty = np.zeros(0)
            return empty, empty, empty.astype(np.int64)
        m = self.name_code == self.names.index(name)
        return self.timestamp[m], self.value[m], self.source_address[m]

    def counts(self) -> dict[str, int]:
        """Return ``{name: number of measurements}``."""
        counts: Union[NDArray[np.intp], list[int]] = \
            np.bincount(self.name_code, minlength=len(self.names)) if len(self) else []
        return {name: int(c) for name, c in zip(self.names, counts) if c}


class J1939Ingest:
    """
    Frames in, Measurements out: decoder + BAM reassembly + source selection.

    ``feed(frame) -> list[Measurement]``; ``decode(frame) -> list[DecodedValue]`` and
    ``measure(values)`` are the two halves (the CLI's ``decode`` uses the first). ``stats``
    merges the decoder's counters (:class:`~brake_monitor.j1939.decoder.DecoderStats`) with the
    per-measurement source statistics (``stats.measurements``).
    """

    def __init__(self, config: Optional[J1939Config] = None) -> None:
        self.config = config if config is not None else J1939Config()
        self.table = self.config.table()
        self.decoder = J1939Decoder(self.table, self.config.bam_timeout_s)
        self.mapper = MeasurementMapper(self.config, self.table)
        #: VI / SPN 237: the VIN as text, per source (not a Measurement; identification.py)
        self.identification = VehicleIdentification()
        self.identification.attach(self.decoder.transport)
        self.decoder.attach_measurements(self.mapper.targets(), Measurement,
                                         MeasurementMapper._switch, self.mapper.convert)
        self.decode = self.decoder.decode
        self.measure = self.mapper.convert
        # the bound fused path, one call less (replaces the method below)
        self.feed = self.decoder.decode_measure  # type: ignore[method-assign, assignment]

    def feed(self, frame: CanFrame) -> list[Measurement]:  # noqa: F811 - the doc of self.feed
        """
        Return the Measurements carried by one frame (often none).

        ``measure(decode(frame))`` with the decoding and the source selection fused per
        parameter group (generated code, no DecodedValues in between).
        """
        return self.decoder.decode_measure(frame)

    def feed_arrays(self, arrays: FrameArrays) -> MeasurementBatch:
        """
        Return the :class:`MeasurementBatch` of columnar frames (the bag-replay hot path).

        ``arrays``: :class:`~brake_monitor.frames.FrameArrays`, e.g. a chunk of
        ``BagFrameReader.read_arrays()``. The same Measurements in the same order, and the
        same counters, as ``feed`` frame by frame; chunks continue one stream, and the two
        paths can be mixed.
        """
        return self.mapper.convert_batch(self.decoder.decode_arrays(arrays))

    def feed_batch(self, frames: Iterable[CanFrame]) -> MeasurementBatch:
        """Return the :class:`MeasurementBatch` of a sequence of CanFrame (numpy decoding)."""
        return self.mapper.convert_batch(self.decoder.decode_batch(frames))

    def measure_batch(self, batch: DecodedBatch) -> MeasurementBatch:
        """Return the :class:`MeasurementBatch` of a :class:`~.batch.DecodedBatch`."""
        return self.mapper.convert_batch(batch)

    def feed_all(self, frames: Iterable[CanFrame]) -> list[Measurement]:
        """Feed an iterable of frames; return all Measurements in order."""
        out: list[Measurement] = []
        for f in frames:
            out.extend(self.feed(f))
        return out

    def finish(self) -> None:
        """End of input (end of a log or bag): count unfinished BAM sessions."""
        self.decoder.finish()

    @property
    def stats(self) -> DecoderStats:
        """Return the decoder's stats with ``measurements`` (per-name source use) added."""
        st = self.decoder.stats
        st.measurements = self.mapper.stats()
        return st
