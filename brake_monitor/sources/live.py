# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Live CAN: any python-can interface chosen by parameters, opened so that nothing can be sent.

A monitor never transmits on the vehicle bus. Two layers make sure of it:

1. The python-can bus is wrapped in :class:`ReceiveOnlyBus`, whose ``send`` and
   ``send_periodic`` raise :class:`SendForbiddenError`; the raw bus is not exposed.
2. Where the interface has a listen-only (silent) mode, it is requested (``listen_only=True``,
   the default): pcan and systec ``state=BusState.PASSIVE``, kvaser ``driver_mode=False``,
   vector / slcan / nixnet ``listen_only=True``, cantact ``monitor=True``, seeedstudio
   ``operation_mode='silent'``. Then the controller does not even acknowledge frames. SocketCAN
   has no such switch in python-can; set it on the link: ``ip link set can0 type can bitrate
   250000 listen-only on``. ``virtual`` and ``udp_multicast`` have no silent mode (layer 1 only).

Time stamps are python-can's ``Message.timestamp``: on SocketCAN the kernel receive time
(SO_TIMESTAMPNS), on adapters their hardware/driver time, in epoch seconds.

Error frames (CAN_ERR_FLAG; ``arbitration_id`` = error class) are counted and also yielded as
``CanFrame(is_error=True)`` for the decoder's counters. Error class 0x40 is bus-off, 0x100
restarted; class 0x04 with data[1] gives warning/passive levels (linux/can/error.h). A failing
``recv`` (interface unplugged, link down, bus shut down) marks the source disconnected; it then
reopens the bus with exponential back-off (``reconnect_initial_s`` doubling up to
``reconnect_max_s``), reset after a successful open. :meth:`LiveFrameSource.state` returns a
snapshot for diagnostics.
"""

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
import os
import socket
import struct
import threading
import time
from typing import Any, NoReturn, Optional

from brake_monitor.errors import BrakeMonitorError, ConfigError
from brake_monitor.frames import CanFrame
from brake_monitor.sources.base import FrameReader, one_line
from brake_monitor.sources.can_import import import_can

# linux/can/error.h
CAN_ERR_TX_TIMEOUT = 0x001
CAN_ERR_LOSTARB = 0x002
CAN_ERR_CRTL = 0x004
CAN_ERR_PROT = 0x008
CAN_ERR_TRX = 0x010
CAN_ERR_ACK = 0x020
CAN_ERR_BUSOFF = 0x040
CAN_ERR_BUSERROR = 0x080
CAN_ERR_RESTARTED = 0x100
CAN_ERR_CRTL_WARNING = 0x04 | 0x08
CAN_ERR_CRTL_PASSIVE = 0x10 | 0x20
CAN_ERR_CRTL_ACTIVE = 0x40

#: Bus states reported in diagnostics.
BUS_STATES = ('connecting', 'active', 'error_warning', 'error_passive', 'bus_off',
              'disconnected', 'closed')

#: Bits of a 29-bit CAN frame with 8 data bytes before bit stuffing: the shortest such frame,
#: so bit rate / FRAME_BITS bounds the frames a bus carries per second (250 kbit/s: 1,908).
FRAME_BITS = 131
#: Bit rate assumed for the receive buffer when the interface has none (udp_multicast).
DEFAULT_BUFFER_BITRATE = 1_000_000
#: Kernel memory one queued frame takes in a socket receive buffer (skb truesize, B), with a
#: margin: measured 832 for a python-can udp_multicast datagram (164 B) on loopback; a
#: SocketCAN frame takes less.
SKB_BYTES_PER_FRAME = 1280
#: Traffic the socket receive buffer holds while the receive thread is not scheduled (s).
RECEIVE_BUFFER_S = 1.0
#: Frames the receive thread may queue for the decoder before it counts them lost (s of a
#: full bus at the buffer bit rate).
QUEUE_S = 10.0
#: Pause of the receive thread after it took every frame queued (s): batches the wake-ups.
RECEIVE_POLL_S = 0.001
SO_RCVBUFFORCE = getattr(socket, 'SO_RCVBUFFORCE', 33)  # Linux: beyond rmem_max (CAP_NET_ADMIN)
# The kernel's per-socket drop counter sk_drops (frames or datagrams the full receive buffer
# refused): SO_RXQ_OVFL delivers it as ancillary data with every recvmsg, but python-can's
# SocketcanBus neither asks for it nor passes it on (its capture_message reads exactly one
# control message, the SO_TIMESTAMPNS time, into a buffer sized for that one). The same
# counter is read with getsockopt(SO_MEMINFO) (Linux 4.12), element SK_MEMINFO_DROPS of
# SK_MEMINFO_VARS u32s (include/uapi/linux/sock_diag.h), on any socket, at no cost per frame.
SO_MEMINFO = getattr(socket, 'SO_MEMINFO', 55)
SO_RXQ_OVFL = getattr(socket, 'SO_RXQ_OVFL', 40)
SK_MEMINFO_DROPS = 8
SK_MEMINFO_VARS = 9


def frames_per_s(bitrate: Optional[int]) -> float:
    """Return the most frames/s a bus of ``bitrate`` carries (DEFAULT_BUFFER_BITRATE if None)."""
    return (bitrate or DEFAULT_BUFFER_BITRATE) / FRAME_BITS


def size_receive_buffer(sock: socket.socket, want_bytes: int) -> int:
    """
    Ask for a socket receive buffer of ``want_bytes``; return the size the kernel granted.

    Linux doubles the value given (its bookkeeping share) and caps SO_RCVBUF at
    ``net.core.rmem_max``; SO_RCVBUFFORCE (root or CAP_NET_ADMIN) is tried first.
    """
    for option in (SO_RCVBUFFORCE, socket.SO_RCVBUF):
        try:
            sock.setsockopt(socket.SOL_SOCKET, option, max(want_bytes // 2, 1))
            break
        except OSError:
            continue
    return int(sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF))


def socket_drops(sock: socket.socket) -> Optional[int]:
    """
    Return the kernel's drop counter of ``sock`` (sk_drops, as SO_RXQ_OVFL reports it).

    Read with getsockopt(SO_MEMINFO)[SK_MEMINFO_DROPS]; None where the kernel has no
    SO_MEMINFO (before Linux 4.12, not Linux) or the socket is closed.
    """
    size = 4 * SK_MEMINFO_VARS
    try:
        raw = sock.getsockopt(socket.SOL_SOCKET, SO_MEMINFO, size)
    except (OSError, ValueError):
        return None
    if len(raw) < size:
        return None
    return int(struct.unpack_from(f'{SK_MEMINFO_VARS}I', raw)[SK_MEMINFO_DROPS])


def rxq_ovfl_drops(ancillary: list[tuple[int, int, bytes]]) -> Optional[int]:
    """
    Return the SO_RXQ_OVFL counter in ``ancillary`` (recvmsg's control messages), else None.

    For a receive path that reads the socket itself with SO_RXQ_OVFL enabled: the u32 is the
    socket's sk_drops at the time of the frame (what :func:`socket_drops` reads).
    """
    for level, kind, data in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_RXQ_OVFL and len(data) >= 4:
            return int(struct.unpack_from('I', data)[0])
    return None


def udp_drops(sock: socket.socket) -> Optional[int]:
    """Return the datagrams the kernel dropped for ``sock`` (/proc/net/udp*), None if unknown."""
    try:
        inode = str(os.fstat(sock.fileno()).st_ino)
    except (OSError, ValueError):
        return None
    for table in ('/proc/net/udp', '/proc/net/udp6'):
        try:
            with open(table) as f:
                next(f, None)
                for line in f:
                    cols = line.split()
                    if len(cols) > 12 and cols[9] == inode:
                        return int(cols[12])
        except OSError:
            continue
    return None


def _listen_only_kwargs(interface: str) -> Optional[dict[str, Any]]:
    """Return the python-can keyword arguments selecting listen-only mode, or None."""
    if interface in ('pcan', 'systec'):
        can = import_can()
        return {'state': can.BusState.PASSIVE}
    modes: dict[str, dict[str, Any]] = {
        'kvaser': {'driver_mode': False},
        'vector': {'listen_only': True},
        'slcan': {'listen_only': True},
        'nixnet': {'listen_only': True},
        'cantact': {'monitor': True},
        'seeedstudio': {'operation_mode': 'silent'},
    }
    return modes.get(interface)


class SendForbiddenError(BrakeMonitorError, PermissionError):
    """Raised on any attempt to transmit through a receive-only bus."""


class ReceiveOnlyBus:
    """A python-can bus that can receive and never send."""

    def __init__(self, bus: Any) -> None:
        self.__bus = bus
        self.channel_info = getattr(bus, 'channel_info', '')

    def receive_socket(self) -> Optional[socket.socket]:
        """Return the OS socket frames arrive on (socketcan, udp_multicast), else None."""
        bus = self.__bus
        sock = getattr(bus, 'socket', None)  # socketcan
        if sock is None:
            sock = getattr(getattr(bus, '_multicast', None), '_socket', None)  # udp_multicast
        return sock if isinstance(sock, socket.socket) else None

    def recv(self, timeout: Optional[float] = None) -> Any:
        """Return the next python-can Message, or None after ``timeout`` seconds."""
        return self.__bus.recv(timeout)

    def send(self, *args: Any, **kwargs: Any) -> NoReturn:
        """Refuse: a monitor never transmits on the vehicle bus."""
        raise SendForbiddenError('this CAN bus is receive-only: a monitor never transmits')

    def send_periodic(self, *args: Any, **kwargs: Any) -> NoReturn:
        """Refuse: a monitor never transmits on the vehicle bus."""
        self.send()

    @property
    def state(self) -> Any:
        """Return python-can's BusState of the underlying bus."""
        return self.__bus.state

    def shutdown(self) -> None:
        """Close the underlying bus."""
        self.__bus.shutdown()

    def __getattr__(self, name: str) -> NoReturn:
        """Refuse anything that is not part of the receive-only surface."""
        raise AttributeError(f'ReceiveOnlyBus has no attribute {name!r} (receive only)')


def open_receive_only(interface: str, channel: Any = None, bitrate: Optional[int] = None,
                      listen_only: bool = True,
                      can_filters: Optional[list[dict[str, Any]]] = None,
                      **kwargs: Any) -> tuple[ReceiveOnlyBus, bool]:
    """Open a python-can bus as a ReceiveOnlyBus; return (bus, listen_only_in_effect)."""
    can = import_can()
    params: dict[str, Any] = {'interface': interface, 'receive_own_messages': False}
    if channel is not None:
        params['channel'] = channel
    if bitrate is not None:
        params['bitrate'] = bitrate
    if can_filters:
        params['can_filters'] = can_filters
    silent = _listen_only_kwargs(interface) if listen_only else None
    if silent:
        params.update(silent)
    params.update(kwargs)
    return ReceiveOnlyBus(can.Bus(**params)), bool(silent)


@dataclass
class LiveState:
    """A snapshot of a live source for diagnostics (units in the names)."""

    interface: str
    channel: str
    bus_state: str
    connected: bool
    listen_only: bool
    frames: int
    frames_per_s: float
    error_frames: int
    bus_off_count: int
    last_error_class: int
    last_frame_age_s: Optional[float]  # None before the first frame
    reconnects: int
    connect_attempts: int
    retry_in_s: float
    last_error: str
    frames_lost: int = 0  # socket buffer overflow (kernel) + decoder queue overflow
    receive_buffer_bytes: int = 0  # granted SO_RCVBUF, 0 = no OS socket
    receive_buffer_s: float = float('nan')  # of a full bus at the bit rate
    queued: int = 0  # received, not yet taken by the decoder


class LiveFrameSource(FrameReader):
    """
    Receive CanFrames from a live python-can bus, with reconnection and diagnostics.

    ``LiveFrameSource(interface='socketcan', channel='can0', bitrate=250000,
    listen_only=True, can_filters=None, kwargs={...}, reconnect_initial_s=0.5,
    reconnect_max_s=30.0, silence_reopen_s=None)``; extra keyword arguments go to ``can.Bus``
    too. ``silence_reopen_s``: reopen the bus after that long without any frame (adapters
    that go quiet instead of failing when unplugged); None = only on errors. Iterate over
    ``frames(stop_event)`` (blocking, runs until stopped or closed), or call
    ``receive(timeout)`` in your own loop; ``state()`` from any thread. ``read_arrays``
    (FrameReader's) collects ``chunk_size`` frames per chunk: for offline use, not live.
    """

    format = 'live CAN bus'  # noqa: A003 - FrameReader.format

    def __init__(self, interface: str, channel: Any = None, bitrate: Optional[int] = None,
                 listen_only: bool = True, can_filters: Optional[list[dict[str, Any]]] = None,
                 kwargs: Optional[dict[str, Any]] = None, reconnect_initial_s: float = 0.5,
                 reconnect_max_s: float = 30.0, rate_window_s: float = 5.0,
                 silence_reopen_s: Optional[float] = None,
                 clock: Callable[[], float] = time.monotonic, **extra: Any) -> None:
        can = import_can()
        if not interface or interface not in can.interfaces.VALID_INTERFACES:
            raise ConfigError('interface', f'unknown python-can interface {interface!r} '
                              f'(known: {", ".join(sorted(can.interfaces.VALID_INTERFACES))})')
        if not 0 < reconnect_initial_s <= reconnect_max_s:
            raise ConfigError('reconnect_initial_s',
                              f'must be > 0 and <= reconnect_max_s ({reconnect_max_s})')
        if silence_reopen_s is not None and silence_reopen_s <= 0:
            raise ConfigError('silence_reopen_s', f'must be > 0 (or None), not {silence_reopen_s}')
        if bitrate is not None and bitrate <= 0:
            raise ConfigError('bitrate', f'must be > 0, not {bitrate}')
        self.interface = interface
        self.channel = channel
        self.bitrate = bitrate
        self.listen_only = listen_only
        self.can_filters = can_filters
        self.bus_kwargs = dict(kwargs or {}, **extra)
        self.reconnect_initial_s = reconnect_initial_s
        self.reconnect_max_s = reconnect_max_s
        self.rate_window_s = rate_window_s
        self.silence_reopen_s = silence_reopen_s
        self._opened_at = 0.0
        self.clock = clock
        self._bus: Optional[ReceiveOnlyBus] = None
        self._lock = threading.Lock()
        self._closed = False
        self._silent = False
        self._backoff = reconnect_initial_s
        self._next_attempt = 0.0
        self._bus_state = 'connecting'
        self._frames = 0
        self._error_frames = 0
        self._bus_off = 0
        self._last_class = 0
        self._last_rx: Optional[float] = None
        self._reconnects = 0
        self._attempts = 0
        self._ever_connected = False
        self._last_error = ''
        # (receive time (clock), frames) within rate_window_s
        self._recent: deque[tuple[float, int]] = deque(maxlen=200_000)
        # the receive thread (start()): python-can Messages waiting for take()
        self._queue: deque[Any] = deque()
        self.queue_limit = int(frames_per_s(bitrate) * QUEUE_S)
        self._queue_lost = 0
        self._kernel_lost = 0  # drops of the sockets closed since (reconnects)
        self._socket: Optional[socket.socket] = None
        self._rcvbuf = 0
        self._receiver: Optional[threading.Thread] = None
        self._first_rx: Optional[float] = None
        # back-off delays used, in order (diagnostics and tests)
        self.open_delays_s: list[float] = []

    # -- connection ---------------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        """Return True while a bus is open."""
        return self._bus is not None

    def _try_open(self) -> bool:
        """Open the bus once; on failure schedule the next attempt with back-off."""
        self._attempts += 1
        try:
            bus, silent = open_receive_only(self.interface, self.channel, self.bitrate,
                                            self.listen_only, self.can_filters,
                                            **self.bus_kwargs)
        except (TypeError, ValueError) as err:
            if not self._ever_connected:
                raise ConfigError('kwargs', f'{self.interface}: {one_line(err)}') from None
            self._failed(err)
            return False
        except Exception as err:  # OSError, CanError: interface absent or unplugged
            self._failed(err)
            return False
        sock = bus.receive_socket()
        granted = 0
        if sock is not None:
            granted = size_receive_buffer(sock, int(frames_per_s(self.bitrate) *
                                                    RECEIVE_BUFFER_S * SKB_BYTES_PER_FRAME))
        with self._lock:
            self._bus, self._silent = bus, silent
            self._socket, self._rcvbuf = sock, granted
            if self._ever_connected:
                self._reconnects += 1
            self._ever_connected = True
            self._bus_state = 'active'
            self._backoff = self.reconnect_initial_s
            self._opened_at = self.clock()
        return True

    def _failed(self, err: BaseException) -> None:
        now = self.clock()
        with self._lock:
            self._last_error = one_line(err)
            self._bus_state = 'disconnected' if self._ever_connected else 'connecting'
            self.open_delays_s.append(self._backoff)
            self._next_attempt = now + self._backoff
            self._backoff = min(self._backoff * 2.0, self.reconnect_max_s)

    def _lost(self, err: BaseException) -> None:
        """Drop a bus whose recv failed; the first reopen is immediate, then back-off."""
        bus = self._bus
        with self._lock:
            self._kernel_lost += self._socket_drops()
            self._bus, self._socket = None, None
            self._last_error = one_line(err)
            self._bus_state = 'disconnected'
            self._next_attempt = self.clock()
        if bus is not None:
            try:
                bus.shutdown()
            except Exception:  # an already broken bus may fail to close; it is gone anyway
                pass

    # -- receiving ----------------------------------------------------------------------------

    def receive(self, timeout: float = 0.2) -> Optional[CanFrame]:
        """
        Return the next CanFrame, or None when none arrived within ``timeout`` seconds.

        Reconnects when the bus is lost (waiting out the back-off within ``timeout``).
        """
        msg = self._receive_message(timeout)
        return None if msg is None else self._accept(msg)

    def _receive_message(self, timeout: float) -> Any:
        """Return the next python-can Message or None; reconnect and silence checks."""
        if self._closed:
            return None
        if self._bus is None:
            wait = self._next_attempt - self.clock()
            if wait > 0:
                time.sleep(min(wait, timeout))
                if self._next_attempt > self.clock():
                    return None
            if not self._try_open():
                return None
        try:
            # open: either it was, or _try_open() just opened it
            msg = self._bus.recv(timeout)  # type: ignore[union-attr]
        except Exception as err:  # CanOperationError, OSError: the interface went away
            if self._closed:  # close() from another thread during recv
                return None  # type: ignore[unreachable]
            self._lost(err)
            return None
        if msg is None:
            if self.silence_reopen_s is not None:
                since = self._last_rx if self._last_rx is not None else self._opened_at
                if self._last_rx is not None and self._last_rx < self._opened_at:
                    since = self._opened_at
                if self.clock() - since > self.silence_reopen_s:
                    self._lost(TimeoutError(f'no frame for {self.silence_reopen_s} s'))
            return None
        self._last_rx = self.clock()
        return msg

    def _to_frame(self, msg: Any) -> CanFrame:
        chan = msg.channel if msg.channel is not None else self.channel
        return CanFrame(msg.timestamp or time.time(), msg.arbitration_id, msg.is_extended_id,
                        bytes(msg.data), msg.dlc, msg.is_error_frame, msg.is_remote_frame,
                        None if chan is None else str(chan), bool(msg.is_fd))

    def _accept(self, msg: Any) -> CanFrame:
        frame = self._to_frame(msg)
        self._account([frame])
        return frame

    def _account(self, frames: list[CanFrame]) -> None:
        """Count received frames (rate, error frames, bus state) under the lock."""
        now = self.clock()
        with self._lock:
            self._frames += len(frames)
            if self._first_rx is None:
                self._first_rx = now
            recent = self._recent
            recent.append((now, len(frames)))
            while recent[0][0] < now - self.rate_window_s:
                recent.popleft()
            for frame in frames:
                if frame.is_error:
                    self._error_frame(frame)
                elif self._bus_state in ('bus_off', 'connecting', 'disconnected'):
                    self._bus_state = 'active'  # traffic again: the controller recovered

    # -- the receive thread: receives and queues, nothing else ---------------------------------

    def start(self, stop: Optional[threading.Event] = None, timeout: float = 0.2) -> None:
        """
        Start a thread that only receives and queues (until ``stop`` or close()).

        The decoder takes the queue with :meth:`take`; a full queue (``QUEUE_S`` of a full
        bus) counts frames as lost instead of growing.
        """
        stop = stop or threading.Event()
        self._receiver = threading.Thread(target=self._receive_loop, args=(stop, timeout),
                                          name='can-receive', daemon=True)
        self._receiver.start()

    def _receive_loop(self, stop: threading.Event, timeout: float) -> None:
        """
        Receive and queue: wait for a frame, take every frame queued, then pause RECEIVE_POLL_S.

        On a busy bus the thread wakes about 1/RECEIVE_POLL_S times a second instead of once
        per frame (4,000 wake-ups/s at 4,000 frames/s); the socket buffer holds 1 s meanwhile.
        """
        queue, receive, limit = self._queue, self._receive_message, self.queue_limit
        pause = RECEIVE_POLL_S
        while not stop.is_set() and not self._closed:
            msg = receive(timeout)
            if msg is None:
                continue
            while msg is not None:
                if len(queue) >= limit:
                    self._queue_lost += 1
                else:
                    queue.append(msg)
                msg = receive(0.0)
            time.sleep(pause)

    def take(self, limit: Optional[int] = None) -> list[CanFrame]:
        """Return the frames the receive thread queued (at most ``limit``), oldest first."""
        queue = self._queue
        n = len(queue) if limit is None else min(limit, len(queue))
        if not n:
            return []
        pop, to_frame = queue.popleft, self._to_frame
        frames = [to_frame(pop()) for _ in range(n)]
        self._account(frames)
        return frames

    def _socket_drops(self) -> int:
        """Return the kernel's drops of the open socket: sk_drops (SocketCAN, UDP), else 0."""
        sock = self._socket
        if sock is None:
            return 0
        drops = socket_drops(sock)
        if drops is None and sock.type == socket.SOCK_DGRAM and \
                sock.family in (socket.AF_INET, socket.AF_INET6):
            drops = udp_drops(sock)  # the same counter, from /proc/net/udp
        return drops or 0

    @property
    def frames_lost(self) -> int:
        """
        Return frames lost: the kernel's socket drops and decoder queue overflow.

        Kernel drops: the socket's sk_drops (:func:`socket_drops`; SocketCAN's SO_RXQ_OVFL
        counter, a UDP socket's /proc/net/udp drops), summed over the sockets of every
        reconnect.
        """
        return self._kernel_lost + self._socket_drops() + self._queue_lost

    def _error_frame(self, frame: CanFrame) -> None:
        cls = frame.arbitration_id & 0x1FFFFFFF
        self._error_frames += 1
        self._last_class = cls
        if cls & CAN_ERR_BUSOFF:
            self._bus_off += 1
            self._bus_state = 'bus_off'
        elif cls & CAN_ERR_RESTARTED:
            self._bus_state = 'active'
        elif cls & CAN_ERR_CRTL and len(frame.data) > 1:
            ctrl = frame.data[1]
            if ctrl & CAN_ERR_CRTL_PASSIVE:
                self._bus_state = 'error_passive'
            elif ctrl & CAN_ERR_CRTL_WARNING:
                self._bus_state = 'error_warning'
            elif ctrl & CAN_ERR_CRTL_ACTIVE:
                self._bus_state = 'active'

    def frames(self, stop: Optional[threading.Event] = None,
               timeout: float = 0.2) -> Iterator[CanFrame]:
        """Yield CanFrames until ``stop`` (a threading.Event) is set or the source is closed."""
        stop = stop or threading.Event()
        while not stop.is_set() and not self._closed:
            frame = self.receive(timeout)
            if frame is not None:
                yield frame

    def __iter__(self) -> Iterator[CanFrame]:
        """Yield CanFrames until closed (see frames())."""
        return self.frames()

    # -- diagnostics --------------------------------------------------------------------------

    def state(self) -> LiveState:
        """Return a LiveState snapshot (thread-safe)."""
        now = self.clock()
        with self._lock:
            recent = self._recent
            while recent and recent[0][0] < now - self.rate_window_s:
                recent.popleft()
            # before a whole window has passed, the rate is over the time since the first frame
            span = 0.0
            if self._first_rx is not None:
                span = min(self.rate_window_s, now - self._first_rx)
            rate = sum(n for _, n in recent) / span if span >= 0.1 else 0.0
            bus_state = 'closed' if self._closed else self._bus_state
            return LiveState(
                interface=self.interface,
                channel='' if self.channel is None else str(self.channel),
                bus_state=bus_state, connected=self._bus is not None,
                listen_only=self._silent, frames=self._frames, frames_per_s=rate,
                error_frames=self._error_frames, bus_off_count=self._bus_off,
                last_error_class=self._last_class,
                last_frame_age_s=None if self._last_rx is None else now - self._last_rx,
                reconnects=self._reconnects, connect_attempts=self._attempts,
                retry_in_s=(max(self._next_attempt - now, 0.0) if self._bus is None else 0.0),
                last_error=self._last_error, frames_lost=self.frames_lost,
                receive_buffer_bytes=self._rcvbuf,
                receive_buffer_s=(self._rcvbuf / (frames_per_s(self.bitrate) *
                                                  SKB_BYTES_PER_FRAME)
                                  if self._rcvbuf else float('nan')),
                queued=len(self._queue))

    def close(self) -> None:
        """Close the bus; frames() ends."""
        self._closed = True
        bus, self._bus = self._bus, None
        if bus is not None:
            bus.shutdown()
