# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
What a field-test data logger records of a simulated descent: ROS 2 bags and candump logs.

:class:`FieldLogger` turns a :class:`~brake_monitor.sim.truck.SimResult` into

- raw J1939 frames (``can_msgs/msg/Frame`` on ``from_can_bus``) encoded by
  :mod:`brake_monitor.j1939.encoder` from the signal table, at the PGN rates of J1939-71
  (``../shared/j1939/signals.md``): EEC1 every 10-20 ms (engine-speed dependent), CCVS1, ETC2,
  ERC1, EBC1, EBC5 every 100 ms, TCO1 every 50 ms, VP, VDS, AMB, VDHR every 1 s, RC and EC1 by
  BAM every 5 s, CVW every 10 s, and the thermocouple module's proprietary PGN from
  ``config/j1939.yaml``. Each ECU runs on its own clock (ppm drift, random phase), frames get
  task jitter and are serialised on a 250 kbit/s bus, and the logger stamps them on receipt.
- GNSS (VP, VDS) from a seeded road alignment, with Gauss-Markov position/altitude errors,
  latency, and outages in tunnels (the frames keep coming with not-available values).
- sensors with the errors real ones have (wheel-speed scale error, tachograph error, ambient
  sensor offset, EBS mass estimate), which ``LoggerSettings.ideal()`` turns off.
- drum thermocouples (``sensor_msgs/msg/Temperature`` on ``test_rig/drum_temperature/<drum>``:
  lag, offset, noise, 0.1 deg C resolution).
- the truth on topics of its own (``truth/...``, standard message types; see docs/simulator.md).

Optional background traffic (``extra_rate_fps``) adds the other ECUs' PGNs of a real truck
(TSC1, ETC1, EEC2, ...) and proprietary frames until the bus carries that many frames per second.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, replace
import math
import os
from typing import Any, Optional, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
from brake_monitor.frames import CanFrame
from brake_monitor.j1939.encoder import J1939Encoder
from brake_monitor.j1939.signals import make_id, PGN_TP_CM
from brake_monitor.physics.resistances import FloatOrArray
import numpy as np
from numpy.typing import ArrayLike, NDArray
import yaml

if TYPE_CHECKING:
    from brake_monitor.j1939.config import J1939Config
    from brake_monitor.physics.road_profile import RoadProfile
    from brake_monitor.sim.truck import SimResult

StrPath = Union[str, 'os.PathLike[str]']

#: Bit rates of a J1939 bus (J1939-11: 250 kbit/s; J1939-14: 500 kbit/s) and of CAN's top.
BITRATES = (250000, 500000, 1000000)


def can_frame_bits(data_bytes: int = 8, stuff_bits: Optional[int] = None) -> int:
    """
    Return the bits a CAN 2.0B data frame with a 29-bit identifier takes on the bus.

    ISO 11898-1: SOF 1, identifier 11, SRR 1, IDE 1, identifier 18, RTR 1, r1 r0 2, DLC 4,
    data 8 n, CRC 15 (118 bits for 8 bytes, the part that is bit-stuffed), then CRC delimiter 1,
    ACK 2, EOF 7 and the 3-bit intermission: 131 bits unstuffed. ``stuff_bits`` None: the
    typical 7 stuff bits of J1939 traffic (about one per 17 stuffed bits; at most
    ``(118 - 1) // 4 = 29``), i.e. 138 bits, the ``LoggerSettings.frame_bits`` default.
    """
    stuffed = 1 + 11 + 1 + 1 + 18 + 1 + 2 + 4 + 8 * data_bytes + 15
    return stuffed + 13 + (7 if stuff_bits is None else stuff_bits)


def stuffed_frame_bits(ids: ArrayLike, data: ArrayLike) -> NDArray[np.int64]:
    """
    Return the exact bus length (bits) of 29-bit frames with 8 data bytes, stuff bits included.

    Builds each frame's bit stream SOF .. data (103 bits, ISO 11898-1 order: identifier bits
    28-18, SRR and IDE recessive, bits 17-0, RTR r1 r0 dominant, DLC 8), appends its CRC-15
    (polynomial 0x4599), counts the stuff bits a transmitter inserts after every 5 equal bits
    (the stuff bit counts toward the next run) and adds the 13 unstuffed bits of the tail.
    """
    ids = np.asarray(ids, dtype=np.uint32)
    payload = np.asarray(data, dtype=np.uint8).reshape(len(ids), 8)
    n = len(ids)
    bits = np.zeros((n, 118), dtype=np.uint8)
    ident = [(ids >> k) & 1 for k in range(28, -1, -1)]
    bits[:, 1:12] = np.stack(ident[:11], axis=1)
    bits[:, 12] = bits[:, 13] = 1                       # SRR, IDE
    bits[:, 14:32] = np.stack(ident[11:], axis=1)
    bits[:, 35] = 1                                     # DLC 8 = 1000 (RTR r1 r0 at 32-34)
    bits[:, 39:103] = np.unpackbits(payload, axis=1)
    crc: NDArray[np.int64] = np.zeros(n, dtype=np.int64)
    for k in range(103):
        nxt = bits[:, k] ^ ((crc >> 14) & 1)
        crc = ((crc << 1) & 0x7FFF) ^ np.where(nxt == 1, 0x4599, 0)
    for k in range(15):
        bits[:, 103 + k] = (crc >> (14 - k)) & 1
    count = np.zeros(n, dtype=np.int64)
    run = np.ones(n, dtype=np.int64)
    last = bits[:, 0].copy()
    for k in range(1, 118):
        stuff = run == 5
        count += stuff
        last = np.where(stuff, 1 - last, last)
        run = np.where(stuff, 1, run)
        b = bits[:, k]
        run = np.where(b == last, run + 1, 1)
        last = b
    count += run == 5
    return 118 + 13 + count


def bus_capacity_fps(bitrate: int, frame_bits: int = 138) -> float:
    """Return the most frames per second a bus of ``bitrate`` carries (100 % load)."""
    return bitrate / frame_bits


def check_bus_load(frames_per_s: float, bitrate: int, frame_bits: int = 138,
                   option: str = 'bitrate') -> None:
    """Raise ConfigError when ``frames_per_s`` is more than the bus can carry."""
    limit = bus_capacity_fps(bitrate, frame_bits)
    if frames_per_s > limit:
        raise ConfigError(option, f'{frames_per_s:,.0f} frames/s is more than a '
                                  f'{bitrate / 1000:g} kbit/s bus carries: at most '
                                  f'{limit:,.0f} frames/s of {frame_bits} bits (29-bit '
                                  'identifier, 8 data bytes, typical bit stuffing)')


#: 2025-05-20T02:00:00Z, a morning test drive in Sichuan (UTC+8): default bag start time.
DEFAULT_START_TIME_S = 1747706400.0
EARTH_RADIUS_M = 6371008.8

# Source addresses (J1939 Digital Annex; signals.md): engine #1, transmission #1, brakes,
# engine retarder, driveline retarder, body controller, tachograph; navigation (chosen).
SA_ENGINE, SA_TRANSMISSION, SA_BRAKES = 0x00, 0x03, 0x0B
SA_ENGINE_RETARDER, SA_DRIVELINE_RETARDER = 0x0F, 0x10
SA_BODY, SA_TACHOGRAPH, SA_NAVIGATION = 0x21, 0xEE, 0x1C

PGN = {'EEC1': 61444, 'CCVS1': 65265, 'ETC2': 61445, 'ERC1': 61440, 'RC': 65249, 'EC1': 65251,
       'EBC1': 61441, 'EBC5': 64964, 'VP': 65267, 'VDS': 65256, 'AMB': 65269, 'CVW': 65136,
       'VDHR': 65217, 'TCO1': 65132, 'EEC3': 65247}


@dataclass(frozen=True)
class LoggerSettings:
    """
    The data logger, the bus and the sensors (values chosen unless stated).

    Periods are nominal (J1939-71); ``rate_scale`` multiplies every rate (0.5 halves the
    traffic). ``eec1_period_s`` None: engine-speed dependent, 20 ms at or below 1,000 rpm to
    10 ms at 2,000 rpm and above.
    """

    start_time_s: float = DEFAULT_START_TIME_S
    channel: str = 'can0'
    bitrate: int = 250000             # J1939-11
    frame_bits: int = 138             # 29-bit ID, 8 bytes, typical stuffing, inter-frame space
    exact_stuffing: bool = False      # each frame's own stuffed length (stuffed_frame_bits)
    eec1_period_s: Optional[float] = None
    rate_scale: float = 1.0
    extra_rate_fps: float = 0.0       # total frames/s with background traffic; 0 = none
    clock_drift_ppm: float = 40.0     # per-ECU oscillator error (standard deviation)
    task_jitter_s: float = 0.0008     # uniform 0..this, send-task jitter
    logger_latency_s: float = 0.00015
    cvw_period_s: float = 10.0        # CVW is on request; the EBS here answers every 10 s
    bam_period_s: float = 5.0
    wheel_speed_error: float = 0.012  # CCVS1 wheel-based speed reads 1.2 % high (worn tyres)
    tacho_speed_error: float = -0.004
    ambient_offset_c: float = 0.6     # AMB sensor in the engine bay air path
    ambient_noise_c: float = 0.1
    mass_estimate_error: float = 0.015  # EBS mass estimate in CVW
    odometer_start_m: float = 412345000.0
    gnss_latency_s: float = 0.15
    gnss_horizontal_sigma_m: float = 2.0
    gnss_horizontal_tau_s: float = 30.0
    gnss_vertical_sigma_m: float = 4.0
    gnss_vertical_tau_s: float = 120.0
    gnss_white_m: float = 0.4
    gnss_speed_sigma_mps: float = 0.05
    gnss_bearing_sigma_deg: float = 0.5
    gnss_outages: bool = True
    tunnels_per_km: float = 0.2
    tunnel_length_m: tuple[float, float] = (150.0, 1200.0)
    gnss_reacquire_s: float = 6.0
    # Vertical GNSS error model (issue 9 part 2): 'gauss_markov' (the one above: sigma 4 m,
    # tau 120 s + white) or 'two_component': a slow component (satellite geometry,
    # atmosphere; gnss_vertical_slow_*) plus a ~1 min one (multipath; gnss_vertical_fast_*)
    # + white (2 x gnss_white_m, as the old model), as the two
    # correlation lengths measured on a receiver's errors (D. L. Wilson, "Correlation of
    # errors", erols.com/dlwilson/gpscorr.htm: a bend near 1 minute) and the OU/AR fits of
    # Schumayer et al., Sensors 20(21) 6050, 2020. Total stationary std ~3.8 m either way.
    gnss_error_model: str = 'gauss_markov'
    gnss_vertical_slow_sigma_m: float = 3.5
    gnss_vertical_slow_tau_s: float = 1800.0
    gnss_vertical_fast_sigma_m: float = 1.5
    gnss_vertical_fast_tau_s: float = 60.0
    thermocouple_period_s: float = 1.0
    thermocouple_tau_s: float = 4.0
    thermocouple_offset_sigma_c: float = 1.0
    thermocouple_noise_c: float = 0.3
    thermocouple_resolution_c: float = 0.1
    thermocouple_pgn: bool = True
    thermocouple_topics: bool = True  # test_rig/drum_temperature/<drum> topics in the bag
    truth_period_s: float = 0.5
    truth_drum_period_s: float = 1.0
    # What the ECUs of the independent truth get wrong (their torques are model estimates):
    eec3_period_s: float = 0.25          # J1939-71: 250 ms (some engines 20 ms)
    friction_error_pct: float = 0.6      # EEC3 SPN 514 reads 0.6 % of reference torque high
    retarder_torque_error: float = -0.04  # ERC1 SPN 520 reads 4 % low
    indicated_torque_error: float = 0.02  # EEC1 SPN 513 reads 2 % high
    # VI (PGN 65260, SPN 237): '' sends none. The engine ECU answers the logger's request at
    # start-up (vin_at_s after the start), by BAM; vin_period_s > 0 repeats the answer (a
    # logger that asks again, e.g. every 60 s, so cut recordings carry it too).
    vin: str = ''
    vin_at_s: float = 1.0
    vin_period_s: float = 0.0

    @classmethod
    def ideal(cls, **overrides: Any) -> LoggerSettings:
        """Return settings with perfect sensors (no errors, noise, lag or outages)."""
        zero: dict[str, Any] = dict.fromkeys((
            'wheel_speed_error', 'tacho_speed_error', 'ambient_offset_c', 'ambient_noise_c',
            'mass_estimate_error', 'gnss_latency_s', 'gnss_horizontal_sigma_m',
            'gnss_vertical_sigma_m', 'gnss_white_m', 'gnss_speed_sigma_mps',
            'gnss_vertical_slow_sigma_m', 'gnss_vertical_fast_sigma_m',
            'gnss_bearing_sigma_deg', 'thermocouple_tau_s', 'thermocouple_offset_sigma_c',
            'thermocouple_noise_c', 'friction_error_pct', 'retarder_torque_error',
            'indicated_torque_error'), 0.0)
        zero['gnss_outages'] = False
        zero.update(overrides)
        return cls(**zero)


class Stream:
    """Frames of one PGN from one sender: scheduled times, identifiers and payloads."""

    def __init__(self, name: str, times: ArrayLike, ids: ArrayLike, data: ArrayLike) -> None:
        self.name = name
        self.times = np.asarray(times, dtype=float)
        self.ids = np.broadcast_to(np.asarray(ids, dtype=np.uint32), self.times.shape)
        self.data = np.asarray(data, dtype=np.uint8).reshape(len(self.times), 8)


@dataclass
class CanFrames:
    """All frames of a recording, sorted by receive time (epoch s)."""

    stamps: NDArray[np.float64]
    ids: NDArray[np.uint32]
    data: NDArray[np.uint8]  # N x 8
    names: NDArray[np.integer[Any]]  # index into stream_names
    stream_names: tuple[str, ...]
    channel: str

    def __len__(self) -> int:
        """Return the number of frames."""
        return len(self.stamps)

    def frame(self, k: int) -> CanFrame:
        """Return frame ``k`` as a CanFrame."""
        return CanFrame(float(self.stamps[k]), int(self.ids[k]), True,
                        self.data[k].tobytes(), 8, channel=self.channel)

    def __iter__(self) -> Iterator[CanFrame]:
        """Yield the CanFrames in time order (converted 65,536 at a time)."""
        ch = self.channel
        block = 1 << 16
        for lo in range(0, len(self.stamps), block):
            hi = lo + block
            raw = self.data[lo:hi].tobytes()
            for k, (ts, cid) in enumerate(zip(self.stamps[lo:hi].tolist(),
                                              self.ids[lo:hi].tolist())):
                yield CanFrame(ts, cid, True, raw[8 * k:8 * k + 8], 8, channel=ch)

    def count(self, name: str) -> int:
        """Return how many frames stream ``name`` has."""
        return int(np.count_nonzero(self.names == self.stream_names.index(name)))


class Route:
    """A seeded horizontal alignment: tangents and circular curves from the profile's start."""

    def __init__(self, profile: RoadProfile, rng: np.random.Generator,
                 step_m: float = 5.0) -> None:
        length = profile.length_m
        x = np.arange(0.0, length + step_m, step_m)
        curvature = np.zeros_like(x)
        pos = 0.0
        while pos < length:
            pos += rng.uniform(100.0, 600.0)          # tangent
            radius = rng.uniform(250.0, 1200.0)       # JTG D20, 80 km/h: R >= 250 m
            arc = radius * math.radians(rng.uniform(10.0, 70.0))
            side = 1.0 if rng.random() < 0.5 else -1.0
            curvature[(x >= pos) & (x < pos + arc)] = side / radius
            pos += arc
        heading = math.radians(profile.start_bearing_deg) + np.concatenate(
            ([0.0], np.cumsum(curvature[:-1] * step_m)))
        east = np.concatenate(([0.0], np.cumsum(np.sin(heading[:-1]) * step_m)))
        north = np.concatenate(([0.0], np.cumsum(np.cos(heading[:-1]) * step_m)))
        self.x, self.heading, self.east, self.north = x, heading, east, north
        self.lat0, self.lon0 = profile.start_lat_deg, profile.start_lon_deg

    def at(self, x: NDArray[np.float64]) -> tuple[Any, Any, Any]:
        """Return (lat_deg, lon_deg, bearing_rad) at horizontal distance(s) ``x``."""
        e = np.interp(x, self.x, self.east)
        n = np.interp(x, self.x, self.north)
        lat = self.lat0 + np.degrees(n / EARTH_RADIUS_M)
        lon = self.lon0 + np.degrees(e / (EARTH_RADIUS_M * math.cos(math.radians(self.lat0))))
        bearing = np.mod(np.interp(x, self.x, self.heading), 2.0 * math.pi)
        return lat, lon, bearing


def _gauss_markov(rng: np.random.Generator, n: int, sigma: float, tau_s: float,
                  dt_s: float) -> NDArray[np.float64]:
    """Return ``n`` samples of a first-order Gauss-Markov process (stationary, std sigma)."""
    out = np.zeros(n)
    if sigma <= 0.0 or n == 0:
        return out
    a = math.exp(-dt_s / tau_s)
    w = rng.standard_normal(n) * sigma * math.sqrt(1.0 - a * a)
    e = rng.standard_normal() * sigma
    for k in range(n):
        e = a * e + w[k]
        out[k] = e
    return out


def tunnels_for(profile: RoadProfile, settings: LoggerSettings,
                rng: np.random.Generator) -> tuple[tuple[float, float], ...]:
    """Return the profile's tunnels, or draw them (at least one on roads over 2 km)."""
    if profile.tunnels_m is not None:
        return tuple(profile.tunnels_m)
    length = profile.length_m
    n = int(rng.poisson(settings.tunnels_per_km * length / 1000.0))
    if length > 2000.0:
        n = max(n, 1)
    out: list[tuple[float, float]] = []
    for _ in range(n):
        tl = rng.uniform(*settings.tunnel_length_m)
        start = rng.uniform(0.1 * length, max(0.1 * length, 0.9 * length - tl))
        out.append((float(start), float(min(start + tl, length))))
    return tuple(sorted(out))


class FieldLogger:
    """
    Record a SimResult as a field-test logger would (see the module docstring).

    ``j1939_config`` (a :class:`~brake_monitor.j1939.config.J1939Config`) supplies the
    proprietary thermocouple PGN; None loads ``config/j1939.yaml``.
    """

    def __init__(self, result: SimResult, settings: Optional[LoggerSettings] = None,
                 seed: Optional[int] = None,
                 j1939_config: Optional[J1939Config] = None) -> None:
        self.result = result
        self.s = settings or LoggerSettings()
        self.seed = result.seed if seed is None else seed
        if j1939_config is None:
            from brake_monitor.j1939.config import load_j1939_config
            j1939_config = load_j1939_config()
        self.j1939 = j1939_config
        self.encoder = J1939Encoder(j1939_config.table())
        self.rng = np.random.default_rng([self.seed, 4])
        self.duration = result.duration_s
        self.t0 = self.s.start_time_s
        self.route = Route(result.profile, np.random.default_rng([self.seed, 5]))
        self.tunnels = tunnels_for(result.profile, self.s, np.random.default_rng([self.seed, 6]))
        self._drift: dict[int, float] = {}  # source address -> clock rate
        self._thermo: Optional[tuple[NDArray[np.float64], NDArray[np.float64]]] = None
        self._frames: Optional[CanFrames] = None

    # -- scheduling --------------------------------------------------------------------------
    def _clock(self, sa: int) -> float:
        d = self._drift.get(sa)
        if d is None:
            d = self._drift[sa] = 1.0 + self.s.clock_drift_ppm * 1e-6 * float(
                self.rng.standard_normal())
        return d

    def _periodic(self, period_s: float, sa: int, phase: Optional[float] = None,
                  start: float = 0.0) -> NDArray[np.float64]:
        period = period_s / self.s.rate_scale * self._clock(sa)
        if phase is None:
            phase = float(self.rng.uniform(0.0, period))
        return np.arange(start + phase, self.duration, period)

    def _eec1_times(self) -> NDArray[np.float64]:
        r = self.result
        if self.s.eec1_period_s is not None:
            return self._periodic(self.s.eec1_period_s, SA_ENGINE)
        # Engine-speed dependent: frames per second = rpm / 100, held to 50..100 per second.
        rate = np.clip(r.engine_speed_rpm / 1000.0 * 50.0, 50.0, 100.0) * self.s.rate_scale
        t = r.time_s
        count = np.concatenate(([0.0], np.cumsum(rate[:-1] * np.diff(t))))
        count /= self._clock(SA_ENGINE)
        k = np.arange(float(self.rng.uniform(0, 1)), count[-1], 1.0)
        return np.interp(k, count, t)

    def _encode(self, name: str, pgn: int, sa: int, times: NDArray[np.float64],
                columns: Mapping[Any, Any], priority: Optional[int] = None) -> Stream:
        """Encode one frame per time; ``columns`` maps signal keys to arrays (NaN = N/A)."""
        keys = list(columns)
        cols = [np.broadcast_to(np.asarray(columns[k], dtype=float), times.shape).tolist()
                for k in keys]
        payload = self.encoder.payload
        out = bytearray()
        for row in zip(*cols):
            values = {k: (None if v != v else v) for k, v in zip(keys, row)}
            out += payload(pgn, values, sa)
        d = self.encoder.table.find(pgn, sa)
        cid = make_id(d.pgn, sa, d.priority if priority is None else priority)
        return Stream(name, times, cid, np.frombuffer(bytes(out), dtype=np.uint8))

    def _sampled(self, name: str, sa: int, period_s: float,
                 columns: Callable[[NDArray[np.float64]], Mapping[Any, Any]],
                 phase: Optional[float] = None) -> Stream:
        """
        Encode PGN ``name`` (its acronym before any ``_``) from ``sa`` every ``period_s``.

        ``columns(times)`` returns the signals at the send times (after their random phase
        is drawn, as each stream always drew it).
        """
        times = self._periodic(period_s, sa, phase)
        return self._encode(name, PGN[name.partition('_')[0]], sa, times, columns(times))

    def _bam(self, name: str, pgn: int, sa: int, values: Mapping[Any, Any],
             phase: Optional[float]) -> Stream:
        """Send ``values`` of a multi-packet group by BAM every ``bam_period_s``."""
        times = self._periodic(self.s.bam_period_s, sa, phase=phase)
        ts: list[float] = []
        ids: list[int] = []
        data: list[bytes] = []
        for t in times:
            frames = self.encoder.encode(pgn, values, sa, timestamp=float(t),
                                         packet_interval_s=0.05)
            for f in frames:
                if f.timestamp < self.duration:
                    ts.append(f.timestamp + float(self.rng.uniform(0, 0.002)))
                    ids.append(f.arbitration_id)
                    data.append(f.data)
        return Stream(name, ts, ids, np.frombuffer(b''.join(data), dtype=np.uint8))

    def _vin_stream(self, streams: list[Stream]) -> Stream:
        """
        Return VI (PGN 65260) with ``vin`` from the engine (SA 0), by BAM (J1939-21).

        Sent ``vin_at_s`` after the start, then every ``vin_period_s`` when that is positive;
        each one waits until the engine's other BAM (EC1) is over, since J1939-21 allows one
        BAM per sender at a time. Its own random numbers: the other streams are the same with
        and without a VIN.
        """
        from brake_monitor.j1939.identification import vi_frames, vi_payload
        s = self.s
        rng = np.random.default_rng([self.seed, 11])
        clock = self._clock(SA_ENGINE)
        times = (np.arange(s.vin_at_s, self.duration, s.vin_period_s * clock)
                 if s.vin_period_s > 0.0 else np.array([s.vin_at_s]))
        busy = _bam_busy(streams, make_id(PGN_TP_CM, SA_ENGINE, 7), 0.05)
        span = ((len(vi_payload(s.vin)) + 6) // 7 + 1) * 0.05
        ts: list[float] = []
        ids: list[int] = []
        data: list[bytes] = []
        for t in times:
            t = _free_time(float(t), span, busy)
            for f in vi_frames(s.vin, SA_ENGINE, t, packet_interval_s=0.05):
                if f.timestamp < self.duration:
                    ts.append(f.timestamp + float(rng.uniform(0, 0.002)))
                    ids.append(f.arbitration_id)
                    data.append(f.data)
        return Stream('VI', ts, ids, np.frombuffer(b''.join(data), dtype=np.uint8))

    # -- signals -----------------------------------------------------------------------------
    def thermocouples(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return (times, readings N x drums) of the test-rig thermocouples, relative time."""
        if self._thermo is not None:
            return self._thermo
        r, s = self.result, self.s
        rng = np.random.default_rng([self.seed, 7])
        temps = r.drum_temp_c
        lagged = temps.copy()
        if s.thermocouple_tau_s > 0.0:
            a = 1.0 - math.exp(-r.dt_s / s.thermocouple_tau_s)
            y = temps[0].copy()
            for k in range(len(temps)):
                y += a * (temps[k] - y)
                lagged[k] = y
        times = np.arange(0.0, self.duration, s.thermocouple_period_s)
        idx = np.clip(np.searchsorted(r.time_s, times), 0, len(r.time_s) - 1)
        n = temps.shape[1]
        offset = s.thermocouple_offset_sigma_c * rng.standard_normal(n)
        noise = s.thermocouple_noise_c * rng.standard_normal((len(times), n))
        reading = lagged[idx] + offset + noise
        if s.thermocouple_resolution_c > 0.0:
            reading = np.round(reading / s.thermocouple_resolution_c) * \
                s.thermocouple_resolution_c
        self._thermo = (times, reading)
        return self._thermo

    def _vertical_error(self, rng: np.random.Generator, n: int,
                        dt: float) -> NDArray[np.float64]:
        """Return ``n`` vertical GNSS errors (m) of the chosen ``gnss_error_model``."""
        s = self.s
        if s.gnss_error_model == 'two_component':
            slow = _gauss_markov(rng, n, s.gnss_vertical_slow_sigma_m,
                                 s.gnss_vertical_slow_tau_s, dt)
            fast = _gauss_markov(rng, n, s.gnss_vertical_fast_sigma_m,
                                 s.gnss_vertical_fast_tau_s, dt)
            return slow + fast + 2.0 * s.gnss_white_m * rng.standard_normal(n)
        if s.gnss_error_model != 'gauss_markov':
            raise ValueError(f'LoggerSettings.gnss_error_model {s.gnss_error_model!r}: '
                             "expected 'gauss_markov' or 'two_component'")
        return _gauss_markov(rng, n, s.gnss_vertical_sigma_m, s.gnss_vertical_tau_s, dt) + \
            2.0 * s.gnss_white_m * rng.standard_normal(n)

    def gnss(self, times: NDArray[np.float64]) -> dict[str, NDArray[Any]]:
        """Return GNSS fixes at frame ``times``: dict of arrays, NaN during outages."""
        r, s = self.result, self.s
        rng = np.random.default_rng([self.seed, 8])
        n = len(times)
        t_fix = np.maximum(times - s.gnss_latency_s, 0.0)
        x = r.at('chainage_m', t_fix)
        lat, lon, bearing = self.route.at(x)
        dt = s.thermocouple_period_s if n < 2 else float(np.median(np.diff(times)))
        e_n = _gauss_markov(rng, n, s.gnss_horizontal_sigma_m, s.gnss_horizontal_tau_s, dt) + \
            s.gnss_white_m * rng.standard_normal(n)
        e_e = _gauss_markov(rng, n, s.gnss_horizontal_sigma_m, s.gnss_horizontal_tau_s, dt) + \
            s.gnss_white_m * rng.standard_normal(n)
        e_u = self._vertical_error(rng, n, dt)
        lat = lat + np.degrees(e_n / EARTH_RADIUS_M)
        lon = lon + np.degrees(e_e / (EARTH_RADIUS_M * math.cos(math.radians(self.route.lat0))))
        alt = r.at('elevation_m', t_fix) + e_u
        grade = r.step_at('grade', t_fix)
        speed = r.at('speed_mps', t_fix) / np.sqrt(1.0 + grade * grade)  # horizontal
        speed = np.maximum(speed + s.gnss_speed_sigma_mps * rng.standard_normal(n), 0.0)
        bearing = np.mod(bearing + np.radians(s.gnss_bearing_sigma_deg)
                         * rng.standard_normal(n), 2.0 * math.pi)
        out = np.zeros(n, dtype=bool)
        if s.gnss_outages:
            last_in = -1e9
            for k in range(n):
                inside = any(a <= x[k] <= b for a, b in self.tunnels)
                if inside:
                    last_in = t_fix[k]
                out[k] = inside or t_fix[k] - last_in < s.gnss_reacquire_s
        fix = {'latitude_deg': lat, 'longitude_deg': lon, 'altitude_m': alt,
               'speed_mps': speed, 'bearing_rad': bearing}
        for name in fix:
            fix[name] = np.where(out, np.nan, fix[name])
        fix['outage'] = out
        return fix

    def streams(self) -> list[Stream]:
        """Return every Stream of the recording (scheduled, not yet on the bus)."""
        s = self.s
        streams: list[Stream] = []
        for part in (self._engine_streams, self._vehicle_speed_streams,
                     self._transmission_streams, self._retarder_streams, self._brake_streams,
                     self._tachograph_streams, self._navigation_streams,
                     self._vehicle_state_streams):
            streams.extend(part())
        if s.thermocouple_pgn:
            streams.extend(self._thermocouple_streams())
        if s.vin:
            streams.append(self._vin_stream(streams))
        if s.extra_rate_fps > 0.0:
            have = sum(len(x.times) for x in streams) / max(self.duration, 1e-9)
            streams.extend(background_streams(self, s.extra_rate_fps - have))
        if not self.independent:  # the paper truth's EEC3 last: the others' jitter draws stay
            streams.sort(key=lambda x: x.name == 'EEC3')
        return streams

    def _at(self, name: str, times: FloatOrArray) -> Any:
        """Return recorded signal ``name`` interpolated at ``times``."""
        return self.result.at(name, times)

    def _held(self, name: str, times: FloatOrArray) -> Any:
        """Return recorded signal ``name`` held from the last step before ``times``."""
        return self.result.step_at(name, times)

    @property
    def independent(self) -> bool:
        """Return True for the independent truth (EEC3 friction, ERC1 compression brake)."""
        return getattr(self.result.truck_settings, 'truth', 'paper') == 'independent'

    def _engine_streams(self) -> list[Stream]:
        """
        Return EEC1 (SPN 899, 512, 513, 190) at its engine-speed dependent rate, and EEC3.

        As a real ECU (both truths): SPN 513 is the indicated torque (net + friction, plus the
        independent truth's accessories) while fuelled, 0 % in fuel cut, and EEC3 (SPN 514
        friction, 2978 accessories) comes every ``eec3_period_s``. The paper truth reports its
        Table 6 parts exactly (SPN 2978 0 %: Table 6 contains the accessories); only the
        independent truth's ECU errs (``*_error`` settings).
        """
        ref_eng = float(self.result.config.vehicle.max_torque_nm)
        ind = self.independent
        tm = self._eec1_times()
        fuelled = self._held('throttle', tm) > 0
        drive = self._at('indicated_torque_nm', tm) / ref_eng * 100.0 * (
            1.0 + (self.s.indicated_torque_error if ind else 0.0))
        drive = np.where(fuelled, drive, 0.0)
        out = [self._encode('EEC1', PGN['EEC1'], SA_ENGINE, tm, {
            899: np.where(fuelled, 1.0, 0.0),
            512: drive, 513: drive, 190: self._at('engine_speed_rpm', tm)})]
        # the paper truth's EEC3 phase from a stream of its own: the other ECUs' phases stay
        phase = None if ind else float(np.random.default_rng([self.seed, 10]).uniform(
            0.0, self.s.eec3_period_s / self.s.rate_scale))
        tm = self._periodic(self.s.eec3_period_s, SA_ENGINE, phase)
        fric = self._at('friction_torque_nm', tm) / ref_eng * 100.0 + \
            (self.s.friction_error_pct if ind else 0.0)
        para = self._held('parasitic_torque_nm', tm) / ref_eng * 100.0
        out.append(self._encode('EEC3', PGN['EEC3'], SA_ENGINE, tm, {514: fric, 2978: para}))
        return out

    def _vehicle_speed_streams(self) -> list[Stream]:
        """Return CCVS1 of the engine (SPN 84 wheel speed, 597 brake, 598 clutch) and body."""
        at, held, s = self._at, self._held, self.s
        return [self._sampled('CCVS1', SA_ENGINE, 0.1, lambda tm: {
            70: 0.0, 84: np.maximum(at('speed_mps', tm), 0) * 3.6 * (1 + s.wheel_speed_error),
            595: 0.0, 596: 0.0, 597: np.where(held('brake_demand_kpa', tm) > 0, 1.0, 0.0),
            598: held('clutch', tm)}),
            self._sampled('CCVS1_body', SA_BODY, 0.1, lambda tm: {70: 0.0})]

    def _transmission_streams(self) -> list[Stream]:
        """Return ETC2 (SPN 524 selected, 526 actual ratio, 523 current gear)."""
        held = self._held

        def etc2(tm: NDArray[np.float64]) -> dict[int, Any]:
            ratio = held('gear_ratio', tm)
            return {524: held('selected_gear', tm), 526: np.where(ratio > 0, ratio, np.nan),
                    523: held('gear', tm)}
        return [self._sampled('ETC2', SA_TRANSMISSION, 0.1, etc2)]

    def _retarder_streams(self) -> list[Stream]:
        """
        Return ERC1 and RC of the engine retarder, EC1, and of a driveline retarder if any.

        ERC1 SPN 520 / 1717 are percent of the RC reference torque (SPN 556); EC1 carries the
        engine reference torque (SPN 544).
        """
        r, at, held = self.result, self._at, self._held
        ref_eng = float(r.config.vehicle.max_torque_nm)
        ref_ret = float(r.retarder_reference_torque_nm)
        scale = 1.0 + (self.s.retarder_torque_error if self.independent else 0.0)

        def engine_erc1(tm: NDArray[np.float64]) -> dict[int, Any]:
            # the compression brake only (friction is EEC3's), as the retarder ECU estimates it
            t_eb = at('compression_brake_torque_nm', tm) * scale
            return _erc1_columns(held('engine_brake_on', tm) > 0, t_eb,
                                 at('engine_brake_available_nm', tm), ref_ret)
        out = [self._sampled('ERC1', SA_ENGINE_RETARDER, 0.1, engine_erc1)]
        out.append(self._bam('RC', PGN['RC'], SA_ENGINE_RETARDER, {556: ref_ret}, 2.9))
        out.append(self._bam('EC1', PGN['EC1'], SA_ENGINE, {544: ref_eng}, 0.7))
        ret_max = r.truck_settings.retarder_max_torque_nm
        if ret_max > 0.0:
            def driveline_erc1(tm: NDArray[np.float64]) -> dict[int, Any]:
                t_ret = at('retarder_torque_nm', tm)
                return _erc1_columns(t_ret > 0, t_ret, ret_max, ret_max)
            out.append(self._sampled('ERC1_driveline', SA_DRIVELINE_RETARDER, 0.1,
                                     driveline_erc1))
            out.append(self._bam('RC_driveline', PGN['RC'], SA_DRIVELINE_RETARDER,
                                 {556: float(round(ret_max))}, 3.6))
        return out

    def _brake_streams(self) -> list[Stream]:
        """Return EBC1 (SPN 1121, 521 brake pedal, 973) and EBC5 (SPN 2919 foundation brake)."""
        r, held = self.result, self._held
        p0 = r.truck_settings.brake_threshold_kpa
        max_p = r.driver_settings.max_pressure_kpa

        def ebc1(tm: NDArray[np.float64]) -> dict[int, Any]:
            demand = held('brake_demand_kpa', tm)
            return {1121: np.where(demand > 0, 1.0, 0.0),
                    521: np.clip(demand / max_p * 100.0, 0.0, 100.0),
                    973: np.where(held('engine_brake_on', tm) > 0, 100.0, 0.0)}
        return [self._sampled('EBC1', SA_BRAKES, 0.1, ebc1),
                self._sampled('EBC5', SA_BRAKES, 0.1, lambda tm: {
                    3839: np.nan,
                    2919: np.where(self._at('brake_pressure_kpa', tm) > p0 + 5.0, 1.0, 0.0)})]

    def _tachograph_streams(self) -> list[Stream]:
        """Return TCO1 (SPN 1624 tachograph vehicle speed)."""
        error = self.s.tacho_speed_error
        return [self._sampled('TCO1', SA_TACHOGRAPH, 0.05, lambda tm: {
            1624: np.maximum(self._at('speed_mps', tm), 0) * 3.6 * (1 + error)})]

    def _navigation_streams(self) -> list[Stream]:
        """Return VP (SPN 584, 585 position) and VDS (SPN 165, 517, 580 altitude) of the GNSS."""
        tm = self._periodic(1.0, SA_NAVIGATION)
        fix = self.gnss(tm)
        out = [self._encode('VP', PGN['VP'], SA_NAVIGATION, tm, {
            584: fix['latitude_deg'], 585: fix['longitude_deg']})]
        tm_vds = tm + 0.002
        out.append(self._encode('VDS', PGN['VDS'], SA_NAVIGATION, tm_vds, {
            165: np.degrees(fix['bearing_rad']), 517: fix['speed_mps'] * 3.6, 583: np.nan,
            580: fix['altitude_m']}))
        return out

    def _vehicle_state_streams(self) -> list[Stream]:
        """Return AMB (SPN 108, 171), VDHR (SPN 917, 918 distance) and CVW (SPN 1585, 1760)."""
        r, s, at = self.result, self.s, self._at

        def amb(tm: NDArray[np.float64]) -> dict[int, Any]:
            noise = s.ambient_noise_c * self.rng.standard_normal(len(tm))
            return {108: at('pressure_kpa', tm), 171: at('ambient_c', tm) + s.ambient_offset_c
                    + noise}

        def vdhr(tm: NDArray[np.float64]) -> dict[int, Any]:
            dist = at('distance_m', tm) * (1 + s.wheel_speed_error)
            return {917: s.odometer_start_m + dist, 918: dist}
        return [self._sampled('AMB', SA_ENGINE, 1.0, amb),
                self._sampled('VDHR', SA_ENGINE, 1.0, vdhr),
                self._sampled('CVW', SA_BRAKES, s.cvw_period_s, lambda tm: {
                    1585: r.truck_settings.powered_vehicle_mass_kg,
                    1760: r.mass_kg * (1 + s.mass_estimate_error)}, phase=0.5)]

    def thermocouple_channel(self, key: str) -> Optional[int]:
        """Return the drum index measured by proprietary signal ``drum_temperature_c.<key>``."""
        names = self.result.drums.names
        if key in names:
            return names.index(key)
        first = f'{key}_1'
        return names.index(first) if first in names else None

    def _thermocouple_streams(self) -> list[Stream]:
        out: list[Stream] = []
        times, reading = self.thermocouples()
        for d in self.j1939.proprietary:
            cols: dict[Any, Any] = {}
            for sig in d.signals:
                if sig.name.startswith('drum_temperature_c.'):
                    j = self.thermocouple_channel(sig.name.split('.', 1)[1])
                    if j is not None:
                        cols[sig.name] = reading[:, j]
            if not cols:
                continue
            # j1939.config sets it for every proprietary PGN
            sa: int = d.source_address  # type: ignore[assignment]
            tm = self._periodic(d.period_s, sa)
            idx = np.clip(np.searchsorted(times, tm, side='right') - 1, 0, len(times) - 1)
            out.append(self._encode(f'{d.acronym}', d.pgn, sa, tm,
                                    {k: c[idx] for k, c in cols.items()}))
        return out

    # -- the bus -----------------------------------------------------------------------------
    def frames(self) -> CanFrames:
        """Return all CAN frames, jittered, serialised on the bus and stamped (CanFrames)."""
        if self._frames is not None:
            return self._frames
        s = self.s
        streams = self.streams()
        times = np.concatenate([x.times for x in streams])
        ids = np.concatenate([x.ids for x in streams])
        data = np.concatenate([x.data for x in streams])
        names = np.concatenate([np.full(len(x.times), i, dtype=np.int16)
                                for i, x in enumerate(streams)])
        bits = stuffed_frame_bits(ids, data) if s.exact_stuffing else None
        check_bus_load(len(times) / max(self.duration, 1e-9), s.bitrate,
                       s.frame_bits if bits is None else int(math.ceil(bits.mean())))
        times = times + self.rng.uniform(0.0, s.task_jitter_s, len(times))
        order = np.argsort(times, kind='stable')
        times, ids, data, names = times[order], ids[order], data[order], names[order]
        if bits is not None:
            bits = bits[order]
        # One frame at a time on the bus: t'_k = max(t_k, t'_{k-1} + tau_{k-1}).
        if bits is not None:
            tau: Any = bits / s.bitrate
            k = np.concatenate(([0.0], np.cumsum(tau[:-1])))
        else:
            tau = s.frame_bits / s.bitrate
            k = np.arange(len(times)) * tau
        on_bus = np.maximum.accumulate(times - k) + k
        stamps = self.t0 + on_bus + tau + s.logger_latency_s
        self._frames = CanFrames(stamps, ids, data, names, tuple(x.name for x in streams),
                                 s.channel)
        return self._frames

    # -- other topics ------------------------------------------------------------------------
    def parameters(self) -> dict[str, Any]:
        """Return the truth and settings of this recording as a plain dict (YAML-able)."""
        r = self.result
        p = r.profile

        def plain(obj: Any) -> Any:
            if isinstance(obj, dict):
                return {str(k): plain(v) for k, v in obj.items()}
            if isinstance(obj, (list, tuple)):
                return [plain(v) for v in obj]
            if isinstance(obj, (np.floating, np.integer)):
                return obj.item()
            return obj

        return plain({
            'seed': r.seed,
            'profile': {'name': p.name, 'source': p.source, 'description': p.description,
                        'length_m': p.length_m, 'drop_m': p.drop_m,
                        'mean_grade': p.mean_grade, 'tunnels_m': list(self.tunnels)},
            'vehicle': asdict(r.config.vehicle),
            'mass_kg': r.mass_kg,
            'driver': asdict(r.driver_settings),
            'truck': asdict(r.truck_settings),
            'ambient': asdict(r.ambient),
            'drums': r.drums.as_dict(),
            'truth': getattr(r.truck_settings, 'truth', 'paper'),
            'truck_parameters': getattr(r, 'truth_parameters', {}),
            'retarder_reference_torque_nm': r.retarder_reference_torque_nm,
            'logger': asdict(self.s),
            'energy_j': {k: float(v) for k, v in r.energy.items()},
            'duration_s': r.duration_s,
        })

    def messages(self, types: Mapping[str, Any]) -> list[tuple[float, str, str, Any]]:
        """
        Return ``[(time_s, topic, msgtype, message)]`` of the non-CAN topics, sorted.

        ``types`` is a rosbags typestore's ``types`` mapping.
        """
        r, s = self.result, self.s
        Time = types['builtin_interfaces/msg/Time']
        Header = types['std_msgs/msg/Header']
        Temperature = types['sensor_msgs/msg/Temperature']
        Float64 = types['std_msgs/msg/Float64']
        Int32 = types['std_msgs/msg/Int32']
        String = types['std_msgs/msg/String']
        NavSatFix = types['sensor_msgs/msg/NavSatFix']
        NavSatStatus = types['sensor_msgs/msg/NavSatStatus']
        out = []

        def header(t: float, frame_id: str) -> Any:
            ns = int(round((self.t0 + t) * 1e9))
            return Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
                          frame_id=frame_id)

        out.append((0.0, 'truth/parameters', 'std_msgs/msg/String',
                    String(data=yaml.safe_dump(self.parameters(), sort_keys=False))))
        times, reading = self.thermocouples()
        var = s.thermocouple_offset_sigma_c ** 2 + s.thermocouple_noise_c ** 2
        names = r.drums.names
        for k, tk in enumerate(times.tolist() if s.thermocouple_topics else ()):
            for j, name in enumerate(names):
                out.append((tk, f'test_rig/drum_temperature/{name}', 'sensor_msgs/msg/Temperature',
                            Temperature(header=header(tk, f'drum_{name}'),
                                        temperature=float(reading[k, j]), variance=var)))
        td = np.arange(0.0, self.duration, s.truth_drum_period_s)
        temps = r.at('drum_temp_c', td)
        groups: dict[str, list[int]] = {}
        for j, g in enumerate(r.drums.group):
            groups.setdefault(g, []).append(j)
        for k, tk in enumerate(td.tolist()):
            for j, name in enumerate(names):
                out.append((tk, f'truth/drum_temperature/{name}', 'sensor_msgs/msg/Temperature',
                            Temperature(header=header(tk, f'drum_{name}'),
                                        temperature=float(temps[k, j]), variance=0.0)))
            for g, js in groups.items():
                out.append((tk, f'truth/drum_temperature/{g}', 'sensor_msgs/msg/Temperature',
                            Temperature(header=header(tk, f'drums_{g}'),
                                        temperature=float(temps[k, js].mean()), variance=0.0)))
        tt = np.arange(0.0, self.duration, s.truth_period_s)
        scalars = {
            'truth/speed': r.at('speed_mps', tt),
            'truth/distance': r.at('distance_m', tt),
            'truth/chainage': r.at('chainage_m', tt),
            'truth/elevation': r.at('elevation_m', tt),
            'truth/grade': r.step_at('grade', tt),
            'truth/engine_speed': r.at('engine_speed_rpm', tt) * math.pi / 30.0,
            'truth/brake_power': r.at('service_brake_force_n', tt) * r.at('speed_mps', tt),
            'truth/engine_brake_force': r.at('engine_brake_force_n', tt),
        }
        gear = r.step_at('gear', tt)
        lat, lon, _ = self.route.at(r.at('chainage_m', tt))
        alt = r.at('elevation_m', tt)
        amb = r.at('ambient_c', tt)
        for k, tk in enumerate(tt.tolist()):
            for topic, arr in scalars.items():
                out.append((tk, topic, 'std_msgs/msg/Float64', Float64(data=float(arr[k]))))
            out.append((tk, 'truth/gear', 'std_msgs/msg/Int32', Int32(data=int(gear[k]))))
            out.append((tk, 'truth/ambient_temperature', 'sensor_msgs/msg/Temperature',
                        Temperature(header=header(tk, 'base_link'), temperature=float(amb[k]),
                                    variance=0.0)))
            out.append((tk, 'truth/fix', 'sensor_msgs/msg/NavSatFix', NavSatFix(
                header=header(tk, 'gnss'), status=NavSatStatus(status=0, service=1),
                latitude=float(lat[k]), longitude=float(lon[k]), altitude=float(alt[k]),
                position_covariance=np.zeros(9), position_covariance_type=0)))
        out.sort(key=lambda m: m[0])
        return out

    def blind(self) -> FieldLogger:
        """
        Return this recording without thermocouples: no test_rig topics, no thermocouple PGN.

        Every other frame and message is the same (same stamps), so a bag and its blind variant
        differ only in the thermocouples.
        """
        frames = self.frames()
        other = replace(self.s, thermocouple_pgn=False, thermocouple_topics=False)
        out = FieldLogger.__new__(FieldLogger)
        out.__dict__.update(self.__dict__)
        out.s = other
        drop = [i for i, n in enumerate(frames.stream_names)
                if any(n == d.acronym for d in self.j1939.proprietary)]
        keep = ~np.isin(frames.names, drop)
        out._frames = CanFrames(frames.stamps[keep], frames.ids[keep], frames.data[keep],
                                frames.names[keep], frames.stream_names, frames.channel)
        return out

    # -- output ------------------------------------------------------------------------------
    def write_bag(self, path: StrPath, storage: str = 'mcap', compress: bool = True,
                  progress: Optional[Callable[[float], object]] = None,
                  leading_slash: bool = False) -> int:
        """
        Write the recording as a new ROS 2 bag at ``path``; return the number of CAN frames.

        Written by :class:`brake_monitor.sources.bag.BagFrameWriter`: frames as ros2_socketcan
        records them, zstd chunk compression for MCAP unless ``compress`` is False (it keeps the
        bundled bag small), a path ending in ``.mcap`` is one MCAP file. Messages of all topics
        are written in time order. ``leading_slash``: every topic as ``ros2 bag record``
        names it (``/from_can_bus``, ``/test_rig/drum_temperature/steer_1``, ...).
        """
        from brake_monitor.sources.bag import BagFrameWriter
        slash = '/' if leading_slash else ''
        writer = BagFrameWriter(path, storage=storage, compress=compress,
                                topic=f'{slash}from_can_bus')
        try:
            frames = self.frames()
            others = [(m[0], slash + m[1], m[2], m[3]) for m in self.messages(writer.types)]
            for _, topic, msgtype, _ in others:
                writer.add_topic(topic, msgtype)
            other_ns = [int(round((self.t0 + m[0]) * 1e9)) for m in others]
            serialize = writer.typestore.serialize_cdr
            j, n_other = 0, len(others)
            step = max(len(frames) // 100, 1)
            for k, frame in enumerate(frames):
                ns = int(round(frame.timestamp * 1e9))
                while j < n_other and other_ns[j] <= ns:
                    m = others[j]
                    writer.write_raw(m[1], serialize(m[3], m[2]), other_ns[j])
                    j += 1
                writer.write(frame)
                if progress is not None and k % step == 0:
                    progress(k / len(frames))
            for m, ns in zip(others[j:], other_ns[j:]):
                writer.write_raw(m[1], serialize(m[3], m[2]), ns)
        except BaseException:
            writer.discard()  # no half-written bag is left behind
            raise
        writer.close()
        return len(frames)

    def write_candump(self, path: StrPath,
                      progress: Optional[Callable[[float], object]] = None) -> int:
        """Write the CAN frames as a candump ``-l`` log file; return the frame count."""
        from brake_monitor.sources.logfile import CandumpWriter
        frames = self.frames()
        step = max(len(frames) // 100, 1)
        with CandumpWriter(path, channel=self.s.channel) as writer:
            for k, frame in enumerate(frames):
                writer.write(frame)
                if progress is not None and k % step == 0:
                    progress(k / len(frames))
        return len(frames)

    def write_truth_csv(self, path: StrPath) -> None:
        """Write the truth at ``truth_period_s`` as CSV (SI units in the column names)."""
        r = self.result
        tt = np.arange(0.0, self.duration, self.s.truth_period_s)
        cols = {'time_s': self.t0 + tt, 'distance_m': r.at('distance_m', tt),
                'chainage_m': r.at('chainage_m', tt), 'elevation_m': r.at('elevation_m', tt),
                'grade': r.step_at('grade', tt), 'speed_mps': r.at('speed_mps', tt),
                'gear': r.step_at('gear', tt),
                'engine_speed_rad_s': r.at('engine_speed_rpm', tt) * math.pi / 30.0,
                'brake_pressure_pa': r.at('brake_pressure_kpa', tt) * 1000.0,
                'brake_power_w': r.at('service_brake_force_n', tt) * r.at('speed_mps', tt),
                'ambient_c': r.at('ambient_c', tt)}
        temps = r.at('drum_temp_c', tt)
        for j, name in enumerate(r.drums.names):
            cols[f'drum_{name}_c'] = temps[:, j]
        with open(path, 'w') as f:
            f.write(','.join(cols) + '\n')
            rows = zip(*[np.asarray(c).tolist() for c in cols.values()])
            for row in rows:
                f.write(','.join(f'{v:.6f}' if isinstance(v, float) else str(v)
                                 for v in row) + '\n')


#: Background PGNs of a real truck (ID, period s), smallest first; the candump recordings in
#: ../shared/data/j1939_real carry TSC1 from the brakes to engine/retarders every 10 ms, etc.
_BACKGROUND = (
    ('EEC2', 0x0CF00300, 0.05), ('LFE', 0x18FEF200, 0.1), ('EBC2', 0x18FEBF0B, 0.1),
    ('EEC3', 0x18FEDF00, 0.25), ('ET1', 0x18FEEE00, 1.0), ('IC1', 0x18FEF600, 0.5),
    ('EFL_P1', 0x18FEEF00, 0.5), ('VEP1', 0x18FEF700, 1.0), ('PROP_21', 0x14FF2121, 0.1),
    ('ETC1', 0x0CF00203, 0.01), ('TSC1_engine', 0x0C00000B, 0.01),
    ('TSC1_retarder', 0x0C000F0B, 0.01), ('TSC1_driveline', 0x0C00100B, 0.01),
    ('TSC1_exhaust', 0x0C00290B, 0.01),
)
_TSC1_IDLE = bytes.fromhex('FCFFFA00FFFFFFFF')  # no override (real recording)


def background_streams(logger: FieldLogger, frames_per_s: float) -> list[Stream]:
    """
    Return streams of other ECUs' traffic adding about ``frames_per_s`` frames per second.

    Standard PGNs the monitor does not use come first (ETC1 carries the shaft speeds, EEC2 the
    accelerator pedal, TSC1 the brakes' idle requests); proprietary B frames at 10 ms fill up
    the rest so the total matches.
    """
    rng = np.random.default_rng([logger.seed, 9])
    r = logger.result
    out = []
    budget = frames_per_s
    for name, cid, period in _BACKGROUND:
        if name == 'EEC3':
            # never random friction: the engine sends its own EEC3 (both truths)
            continue
        rate = logger.s.rate_scale / period
        if budget <= 0.0:
            break
        tm = logger._periodic(period, cid & 0xFF)
        n = len(tm)
        data = np.full((n, 8), 0xFF, dtype=np.uint8)
        if name.startswith('TSC1'):
            data[:] = np.frombuffer(_TSC1_IDLE, dtype=np.uint8)
        elif name == 'ETC1':
            out_rpm = r.at('engine_speed_rpm', tm) / np.maximum(r.at('gear_ratio', tm), 1.0)
            raw = np.round(out_rpm / 0.125).astype(np.uint16)
            data[:, 1], data[:, 2] = raw & 0xFF, raw >> 8
            raw = np.round(r.at('engine_speed_rpm', tm) / 0.125).astype(np.uint16)
            data[:, 5], data[:, 6] = raw & 0xFF, raw >> 8
        elif name == 'EEC2':
            data[:, 1] = np.round(np.clip(r.at('throttle', tm), 0, 1) * 250).astype(np.uint8)
            data[:, 2] = np.round(np.clip(r.at('throttle', tm), 0, 1) * 100).astype(np.uint8)
        else:
            data[:, :4] = rng.integers(0, 0xFB, (1, 4), dtype=np.uint8)
            data[:, 0] = (np.arange(n) & 0xFF).astype(np.uint8)
        out.append(Stream(name, tm, cid, data))
        budget -= rate
    k = 0
    while budget > 1e-9:
        rate = min(100.0, budget)
        period = logger.s.rate_scale / rate
        cid = make_id(0xFF00 + 0x40 + k, 0x31 + (k % 8), 6)
        tm = logger._periodic(period, cid & 0xFF)
        data = rng.integers(0, 256, (len(tm), 8), dtype=np.uint8)
        data[:, 0] = (np.arange(len(tm)) & 0xFF).astype(np.uint8)
        out.append(Stream(f'PROP_FILL_{k}', tm, cid, data))
        budget -= rate
        k += 1
    return out


def _erc1_columns(engaged: ArrayLike, torque_nm: ArrayLike, available_nm: ArrayLike,
                  reference_nm: float) -> dict[int, Any]:
    """
    Return ERC1's signals of a retarder (engine or driveline), in % of its RC reference.

    SPN 900 enable switch (``engaged``), 520 actual torque (braking: negative), 1667 active
    (over 10 % of the reference), 1717 torque available (negative); SPN 556 the reference.
    """
    torque = np.asarray(torque_nm, dtype=float)
    return {900: np.where(engaged, 1.0, 0.0), 520: -torque / reference_nm * 100.0,
            1667: np.where(torque > 0.1 * reference_nm, 1.0, 0.0),
            1717: -np.asarray(available_nm, dtype=float) / reference_nm * 100.0}


def _bam_busy(streams: list[Stream], cm_id: int,
              packet_interval_s: float) -> list[tuple[float, float]]:
    """Return the ``(start, end)`` times of the BAM sessions announced with ``cm_id``."""
    out: list[tuple[float, float]] = []
    for st in streams:
        m = (st.ids == cm_id) & (st.data[:, 0] == 32)  # TP.CM_BAM; byte 3: packets
        for t, packets in zip(st.times[m].tolist(), st.data[m, 3].tolist()):
            out.append((t, t + (packets + 1) * packet_interval_s + 0.005))
    return sorted(out)


def _free_time(t: float, span: float, busy: list[tuple[float, float]]) -> float:
    """Return the first time from ``t`` at which ``span`` s overlap no ``busy`` interval."""
    for start, end in busy:
        if t < end and start < t + span:
            t = end + 0.01
    return t


def logger_settings(**overrides: Any) -> LoggerSettings:
    """Return LoggerSettings with ``overrides`` (None values keep the defaults)."""
    base = LoggerSettings()
    return replace(base, **{k: v for k, v in overrides.items() if v is not None})
