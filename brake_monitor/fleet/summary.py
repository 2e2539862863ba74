# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The summary of one drive: a replay sink that keeps running figures, never the steps.

:class:`DriveSummary` is a :class:`~brake_monitor.replay.pipeline.ReplaySink`: it sees every
Step (estimate + advice) of :meth:`ReplayPipeline.run_arrays` and the decoded position, and
keeps only maxima, minima, sums and the position track thinned to one fix per
:data:`FIX_SPACING_S`, so its memory does not grow with the steps of a drive. Its
:meth:`DriveSummary.row` is the drive's row of ``drives.parquet`` (SI units in the names):

- ``distance_m``: the estimator's distance travelled at the last step (what ``replay``
  prints); ``descent_m``: the sum of ``-grade * d(distance)`` over downhill steps, the height
  lost on the estimated road profile.
- ``peak_<group>_c`` and where: time (``_time_s``), distance (``_distance_m``), position
  (``_lat_deg``, ``_lon_deg``: the GNSS fix nearest in time, SPN 584/585, NaN without one);
  ``peak_temperature_c`` / ``peak_group``: the hottest group.
- ``above_warning_s`` / ``above_warning_m``: time and distance while the hottest group was at or
  above ``warning_c`` (each step's interval since the step before).
- ``min_safe_distance_m`` and where (advice, ``inf`` when never limited).
- ``descending_m``: distance on grades steeper than :data:`DESCENT_GRADE`;
  ``engine_brake_only_share``: its share with no service-brake power (under
  :data:`SERVICE_BRAKE_IDLE_W`) and no brake switch on, the engine brake (and retarder) alone.
- Gear advice: an episode starts when the advisor recommends a gear other than the engaged one;
  it was followed when that gear is engaged within :data:`GEAR_FOLLOW_S` before the advice
  changes. ``gear_advice_given``, ``gear_advice_followed``, ``gear_advice_followed_share``.
"""

from __future__ import annotations

from array import array
import bisect
from collections.abc import Sequence
import math
from typing import Any, Optional, TYPE_CHECKING

from brake_monitor.measurement import Measurement
from brake_monitor.replay.pipeline import Step

if TYPE_CHECKING:
    from brake_monitor.replay.pipeline import ReplaySummary

#: Grade below which the road counts as a descent (signed rise over run: -2 %).
DESCENT_GRADE = -0.02
#: Service-brake power below which the drums are not braked (W).
SERVICE_BRAKE_IDLE_W = 1000.0
#: An advised gear engaged within this time (s) counts as followed.
GEAR_FOLLOW_S = 30.0
#: The position track keeps one fix per this many seconds (bounded memory, s).
FIX_SPACING_S = 1.0
#: A fix farther than this from a step in time gives no position for it (s).
FIX_MAX_AGE_S = 10.0

NAN = float('nan')


class _Peak:
    """The maximum of one drum group and where it happened."""

    __slots__ = ('value', 'time_s', 'distance_m')

    def __init__(self) -> None:
        self.value = -math.inf
        self.time_s = NAN
        self.distance_m = NAN


class DriveSummary:
    """
    Running figures of one drive's Steps (a replay sink); :meth:`row` returns them.

    ``warning_c``: the drum temperature of the warning limit (deg C).
    """

    def __init__(self, warning_c: float) -> None:
        self.warning_c = float(warning_c)
        self.groups: tuple[str, ...] = ()
        self.peaks: list[_Peak] = []
        self.steps = 0
        self.first_time_s = NAN
        self.last_time_s = NAN
        self.last_distance_m = 0.0
        self.descent_m = 0.0
        self.descending_m = 0.0
        self.engine_brake_only_m = 0.0
        self.above_warning_s = 0.0
        self.above_warning_m = 0.0
        self.min_safe_m = math.inf
        self.min_safe_time_s = NAN
        self.min_safe_distance_at_m = NAN
        self.gear_advice_given = 0
        self.gear_advice_followed = 0
        self._episode: Optional[tuple[int, float]] = None  # (advised gear, since time_s)
        self._fix_t = array('d')
        self._fix_lat = array('d')
        self._fix_lon = array('d')
        self._lat: Optional[tuple[float, float]] = None  # (time, value) not yet paired
        self._lon: Optional[tuple[float, float]] = None

    # -- ReplaySink ----------------------------------------------------------------------------

    def measurements(self, measurements: Sequence[Measurement]) -> None:
        """Keep the GNSS position (SPN 584, 585), one fix per FIX_SPACING_S."""
        for m in measurements:
            name = m.name
            if name == 'latitude_deg':
                self._lat = (m.timestamp, m.value)
            elif name == 'longitude_deg':
                self._lon = (m.timestamp, m.value)
            else:
                continue
            if self._lat is not None and self._lon is not None:
                self._add_fix(max(self._lat[0], self._lon[0]), self._lat[1], self._lon[1])
                self._lat = self._lon = None

    def _add_fix(self, t: float, lat: float, lon: float) -> None:
        if not (math.isfinite(lat) and math.isfinite(lon)):
            return
        if self._fix_t and t < self._fix_t[-1] + FIX_SPACING_S:
            return
        self._fix_t.append(t)
        self._fix_lat.append(lat)
        self._fix_lon.append(lon)

    def step(self, step: Step) -> None:
        """Fold one Step into the figures."""
        est = step.estimate
        t = step.timestamp
        if not self.steps:
            self.groups = est.group_names
            self.peaks = [_Peak() for _ in self.groups]
            self.first_time_s = t
            dt = dd = 0.0
        else:
            dt = max(0.0, t - self.last_time_s)
            dd = max(0.0, est.distance_m - self.last_distance_m)
        self.steps += 1
        self.last_time_s = t
        self.last_distance_m = est.distance_m
        hottest = -math.inf
        for peak, temp in zip(self.peaks, est.drum_temperature_c):
            if temp > peak.value:
                peak.value, peak.time_s, peak.distance_m = temp, t, est.distance_m
            hottest = max(hottest, temp)
        if hottest >= self.warning_c:
            self.above_warning_s += dt
            self.above_warning_m += dd
        grade = est.grade
        if grade < 0.0:
            self.descent_m += -grade * dd
        if grade <= DESCENT_GRADE:
            self.descending_m += dd
            if est.service_brake_power_w < SERVICE_BRAKE_IDLE_W and est.braking is not True:
                self.engine_brake_only_m += dd
        advice = step.advice
        if advice is not None:
            safe = advice.safe_distance_m
            if safe < self.min_safe_m:  # NaN (standing) never compares smaller
                self.min_safe_m = safe
                self.min_safe_time_s, self.min_safe_distance_at_m = t, est.distance_m
            self._gear(t, advice.current_gear if advice.current_gear else est.gear,
                       advice.recommended_gear)

    def _gear(self, t: float, engaged: Optional[int], advised: Optional[int]) -> None:
        """Follow gear-advice episodes (see the module docstring)."""
        ep = self._episode
        if ep is not None:
            gear, since = ep
            if engaged == gear:
                if t - since <= GEAR_FOLLOW_S:
                    self.gear_advice_followed += 1
                self._episode = ep = None
            elif advised != gear:
                self._episode = ep = None
        if ep is None and advised and engaged and advised != engaged:
            self.gear_advice_given += 1
            self._episode = (advised, t)

    def close(self) -> None:
        """Finish: nothing to write (the figures are in :meth:`row`)."""

    def discard(self) -> None:
        """Nothing to delete."""

    # -- the row -------------------------------------------------------------------------------

    def position_at(self, t: float) -> tuple[float, float]:
        """Return ``(lat_deg, lon_deg)`` of the fix nearest ``t`` (NaN, NaN: none near)."""
        times = self._fix_t
        if not times or not math.isfinite(t):
            return NAN, NAN
        i = bisect.bisect_left(times, t)
        best = min((j for j in (i - 1, i) if 0 <= j < len(times)),
                   key=lambda j: abs(times[j] - t))
        if abs(times[best] - t) > FIX_MAX_AGE_S:
            return NAN, NAN
        return self._fix_lat[best], self._fix_lon[best]

    def row(self) -> dict[str, Any]:
        """Return the drive's figures: column name -> value."""
        row: dict[str, Any] = {
            'steps': self.steps,
            'distance_m': self.last_distance_m,
            'descent_m': self.descent_m,
        }
        hottest = max(range(len(self.peaks)), key=lambda i: self.peaks[i].value,
                      default=None)
        if hottest is None:
            row.update(peak_temperature_c=NAN, peak_group='')
        else:
            row.update(peak_temperature_c=self.peaks[hottest].value,
                       peak_group=self.groups[hottest])
        for g, peak in zip(self.groups, self.peaks):
            lat, lon = self.position_at(peak.time_s)
            row.update({f'peak_{g}_c': peak.value, f'peak_{g}_time_s': peak.time_s,
                        f'peak_{g}_distance_m': peak.distance_m, f'peak_{g}_lat_deg': lat,
                        f'peak_{g}_lon_deg': lon})
        lat, lon = self.position_at(self.min_safe_time_s)
        row.update({
            'warning_c': self.warning_c,
            'above_warning_s': self.above_warning_s,
            'above_warning_m': self.above_warning_m,
            'min_safe_distance_m': self.min_safe_m,
            'min_safe_time_s': self.min_safe_time_s,
            'min_safe_at_distance_m': self.min_safe_distance_at_m,
            'min_safe_lat_deg': lat,
            'min_safe_lon_deg': lon,
            'descending_m': self.descending_m,
            'engine_brake_only_share': (self.engine_brake_only_m / self.descending_m
                                        if self.descending_m > 0 else NAN),
            'gear_advice_given': self.gear_advice_given,
            'gear_advice_followed': self.gear_advice_followed,
            'gear_advice_followed_share': (self.gear_advice_followed / self.gear_advice_given
                                           if self.gear_advice_given else NAN),
        })
        return row


def quality_row(summary: ReplaySummary, warnings: Sequence[str]) -> dict[str, Any]:
    """Return the data-quality columns of a replay: frames, rejected values, gaps, damage."""
    st = summary.ingest_stats
    stamps = summary.stamps
    return {
        'frames': summary.frames,
        'j1939_frames': st.j1939_frames if st is not None else 0,
        'malformed_frames': st.malformed if st is not None else 0,
        'error_frames': st.error_frames if st is not None else 0,
        'unknown_pgn_frames': st.unknown_pgn if st is not None else 0,
        'measurements': summary.measurements,
        'implausible_values': summary.implausible,
        'stamps_rejected': stamps.rejected if stamps is not None else 0,
        'stamps_late': stamps.late if stamps is not None else 0,
        'clock_steps_back': stamps.clock_steps_back if stamps is not None else 0,
        'gaps': summary.gaps,
        'gap_s': summary.gap_s,
        'source_warnings': len(warnings),
        'first_warning': warnings[0] if warnings else '',
    }


def vin_row(summary: ReplaySummary) -> dict[str, Any]:
    """
    Return the vehicle-identification columns of a replay (VI, PGN 65260 / SPN 237).

    ``vin`` ('' when the bus carried none), ``vin_source_address`` (-1 without a VIN),
    ``vi_messages``, ``vi_invalid`` (completed but not a VIN), ``vi_failed_transfers``
    (corrupt or partial BAM transfers of VI) and ``vin_others`` (';'-joined, other sources'
    VINs when they disagree).
    """
    vi = summary.identification
    vin = summary.vin
    sa = vi.source_of(vin) if vi is not None and vin else None
    others = sorted(set(vi.vins.values()) - {vin}) if vi is not None else []
    return {
        'vin': vin,
        'vin_source_address': sa if sa is not None else -1,
        'vi_messages': vi.messages if vi is not None else 0,
        'vi_invalid': vi.invalid if vi is not None else 0,
        'vi_failed_transfers': vi.failed_transfers if vi is not None else 0,
        'vin_others': ';'.join(others),
    }
