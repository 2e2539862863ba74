# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
ROS 2 bags of raw CAN frames (``can_msgs/msg/Frame``), sqlite3 and MCAP storage, via rosbags.

Frames are recorded as ros2_socketcan records them: topic ``from_can_bus``, ``frame_id "can"``,
header stamp = receive time. ``can_msgs`` need not be installed: the type is registered from its
.msg text. The reader decodes the CDR bytes of each Frame by hand with :mod:`struct` (several
times faster than the generic rosbags deserializer, see ``benchmarks/bench_sources.py``); the
generic path stays available (``decoder='rosbags'``) as a cross-check.
:meth:`BagFrameReader.read_arrays` yields the frames as columns (:class:`FrameArrays`), decoded
with numpy a storage page or MCAP chunk at a time, for ``J1939Decoder.decode_arrays``.
"""

from collections.abc import Callable, Iterable, Iterator
import os
from pathlib import Path
import shutil
from typing import Any, Optional, Union

from brake_monitor.errors import InputError
from brake_monitor.frames import CanFrame, FrameArrays, iter_frame_arrays
from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX, Measurement
from brake_monitor.sources import bag_storage
from brake_monitor.sources.base import FOLDER, FrameReader, FrameWriter, one_line
from brake_monitor.sources.base import register_reader
from brake_monitor.sources.frame_cdr import decode_frame_cdr, DEFAULT_FRAME_ID
from brake_monitor.sources.frame_cdr import encode_frame_cdr
from brake_monitor.sources.topics import resolve_topic, thermocouple_sensor
from brake_monitor.sources.topics import THERMOCOUPLE_PATTERN

__all__ = ['BagFrameReader', 'BagFrameWriter', 'decode_frame_cdr', 'encode_frame_cdr',
           'FRAME_MSG', 'FRAME_TYPE', 'FrameArrays', 'is_bag_path', 'read_bag',
           'read_thermocouples', 'typestore', 'write_bag']

FRAME_TYPE = 'can_msgs/msg/Frame'
DEFAULT_TOPIC = 'from_can_bus'
STORAGES = ('mcap', 'sqlite3')
BAG_SUFFIXES = ('.mcap', '.db3')

#: can_msgs/msg/Frame as ros2_socketcan (ros-industrial can_msgs) defines it.
FRAME_MSG = """\
std_msgs/Header header
uint32 id
bool is_rtr
bool is_extended
bool is_error
uint8 dlc
uint8[8] data
"""

StrPath = Union[str, 'os.PathLike[str]']

_typestores: dict[str, Any] = {}  # name -> rosbags Typestore


def typestore() -> Any:
    """Return the ROS 2 Jazzy rosbags typestore with ``can_msgs/msg/Frame`` registered."""
    store = _typestores.get('jazzy')
    if store is None:
        from rosbags.typesys import get_types_from_msg, get_typestore, Stores
        store = get_typestore(Stores.ROS2_JAZZY)
        store.register(get_types_from_msg(FRAME_MSG, FRAME_TYPE))
        _typestores['jazzy'] = store
    return store


def is_bag_path(path: StrPath) -> bool:
    """Return True when ``path`` is a ROS 2 bag (a directory with bag files, .mcap, .db3)."""
    path = Path(path)
    if path.is_dir():
        return (path / 'metadata.yaml').exists() or any(
            p.suffix in BAG_SUFFIXES for p in path.iterdir())
    return path.suffix.lower() in BAG_SUFFIXES


def _from_message(msg: Any, log_time_ns: int) -> CanFrame:
    """Return the CanFrame of a deserialized rosbags Frame message (generic path)."""
    stamp = (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec) / 1e9
    if not stamp:
        stamp = log_time_ns / 1e9
    data = b'' if msg.is_rtr else bytes(msg.data)
    return CanFrame(stamp, int(msg.id), bool(msg.is_extended), data[:min(msg.dlc, 8)],
                    int(msg.dlc), bool(msg.is_error), bool(msg.is_rtr), msg.header.frame_id)


# ---------------------------------------------------------------------------------------------
# Reader
# ---------------------------------------------------------------------------------------------

class BagFrameReader(FrameReader):
    """
    Iterate over the CAN frames of a ROS 2 bag (directory, ``.mcap`` or ``.db3``).

    ``topic``: the can_msgs/msg/Frame topic (default ``from_can_bus``; ``/from_can_bus``, as
    ``ros2 bag record`` writes it, is the same topic). ``timestamps``:
    ``'header'`` (receive time, default) or ``'log'`` (bag log time). ``decoder``: ``'struct'``
    (fast, default) or ``'rosbags'`` (generic deserializer). Iterating yields CanFrame in bag
    order; every failure (missing bag, missing topic, wrong type, a message that is not a
    Frame) raises InputError naming the bag and, where it applies, the frame. A damaged or
    truncated bag (MCAP or sqlite3 storage) is read as far as it can be: each damage is one line
    in ``warnings`` (and passed to ``on_warning``, when set), with how many frames were read.
    """

    kind = 'bag'
    format = 'ROS 2 bag'  # noqa: A003 - FrameReader.format

    def __init__(self, path: StrPath, topic: str = DEFAULT_TOPIC, timestamps: str = 'header',
                 decoder: str = 'struct') -> None:
        self.path = Path(path)
        self.topic = topic
        if timestamps not in ('header', 'log'):
            raise InputError(f"{path}: timestamps must be 'header' or 'log', not {timestamps!r}")
        if decoder not in ('struct', 'rosbags'):
            raise InputError(f"{path}: decoder must be 'struct' or 'rosbags', not {decoder!r}")
        self.timestamps = timestamps
        self.decoder = decoder
        self.frames_read = 0
        self.message_count = None
        self.other_topics: dict[str, str] = {}  # topic -> message type
        self.warnings: list[str] = []
        self.on_warning: Optional[Callable[[str], None]] = None
        # (storage, files, {topic: type}) of a bag rosbags cannot open
        self._recover: Optional[tuple[str, list[Path], dict[str, str]]] = None
        if not self.path.exists():
            raise InputError(f'{self.path}: no such bag')

    def _warn(self, message: str) -> None:
        """Note one line about damage in the bag (``warnings``, ``on_warning``)."""
        text = f'{self.path}: {message}'
        self.warnings.append(text)
        if self.on_warning is not None:
            self.on_warning(text)

    @classmethod
    def opens_folder(cls, path: Path) -> bool:
        """Return True for a bag folder (metadata.yaml, or a .mcap / .db3 file in it)."""
        return is_bag_path(path)

    def _open(self) -> Any:
        from rosbags.rosbag2 import Reader
        target = self.path
        if target.is_dir() and not (target / 'metadata.yaml').exists():
            # A recorder killed before writing metadata.yaml: read the storage file directly.
            files = sorted(p for p in target.iterdir() if p.suffix in BAG_SUFFIXES)
            if len(files) != 1:
                raise InputError(f'{self.path}: not a ROS 2 bag (no metadata.yaml and '
                                 f'{len(files)} .mcap/.db3 files)')
            target = files[0]
        self.warnings = []
        self._recover = None
        try:
            reader = Reader(target)
            reader.open()
        except InputError:
            raise
        except Exception as err:  # rosbags, sqlite3, yaml and struct errors alike
            problem = f"cannot open bag (truncated or damaged?): {one_line(err).rstrip('.')}"
            self._recover = self._recoverable(target, problem)
            self._warn(f'{problem}; reading what its storage file still holds')
            return None
        return reader

    def _recoverable(self, target: Path,
                     problem: str) -> tuple[str, list[Path], dict[str, str]]:
        """Return ``(storage, files, topics)`` of a bag rosbags cannot open, or raise."""
        try:
            found = bag_storage.storage_files(target)
        except Exception:  # noqa: BLE001 - a damaged metadata.yaml: not readable here
            found = None
        try:
            assert found is not None
            storage, files = found
            topics: dict[str, str] = {}
            if storage == 'mcap':
                for f in files:
                    topics.update(bag_storage.mcap_connections(f))
            else:
                topics = bag_storage.sqlite_connections(files[0])
        except Exception:  # noqa: BLE001 - not a bag at all: the open error says so
            raise InputError(f'{self.path}: {problem}') from None
        return storage, files, topics

    def _connection(self, reader: Any) -> Optional[list[Any]]:
        if reader is None:  # a damaged bag: the topics its storage file holds
            assert self._recover is not None
            types = self._recover[2]
        else:
            types = {c.topic: c.msgtype for c in reader.connections}
        topic = resolve_topic(self.topic, list(types))
        if topic is None:
            have = ', '.join(sorted(types)) or 'none'
            raise InputError(f"{self.path}: no topic '{self.topic}' in bag (topics: {have})")
        self.topic = topic  # as the bag spells it ('/from_can_bus' from ros2 bag record)
        self.other_topics = {t: m for t, m in types.items() if t != topic}
        if reader is None:
            wrong = [types[topic]] if types[topic] != FRAME_TYPE else []
        else:
            wrong = [c.msgtype for c in reader.connections
                     if c.topic == topic and c.msgtype != FRAME_TYPE]
        if wrong:
            raise InputError(f"{self.path}: topic '{self.topic}' has type {wrong[0]}, "
                             f'expected {FRAME_TYPE}')
        if reader is None:
            self.message_count = None
            return None
        conns = [c for c in reader.connections if c.topic == self.topic]
        self.message_count = sum(c.msgcount for c in conns) or None
        return conns

    def __iter__(self) -> Iterator[CanFrame]:
        """Yield the CanFrames on the topic, in bag order."""
        reader = self._open()
        try:
            conns = self._connection(reader)
            yield from self._frames(reader, conns)
        finally:
            _close(reader)

    def _direct(self) -> Optional[tuple[str, list[Path]]]:
        """Return ``(storage, files)`` when the storage files are read here, else None."""
        if self._recover is not None:  # rosbags cannot read it: only the direct readers can
            return self._recover[:2]
        if self.decoder != 'struct':
            return None
        found = bag_storage.storage_files(self.path)
        if found is None:
            return None
        storage, files = found
        if storage == 'sqlite3' or storage == 'mcap' and all(
                bag_storage.mcap_in_order(f) for f in files):
            return found
        return None

    def _messages(self, reader: Any, conns: Optional[list[Any]]) -> Iterator[CanFrame]:
        """Return an iterator of CanFrames: the direct storage path, else rosbags'."""
        use_log = self.timestamps == 'log'
        direct = self._direct()
        if direct is not None:
            storage, files = direct
            if storage == 'sqlite3':
                return bag_storage.sqlite_frames(files, self.topic, use_log, self._warn,
                                                 self._recover is not None)
            return bag_storage.mcap_frames(files, self.topic, use_log, self._warn)
        convert: Callable[[bytes, int], CanFrame]
        if self.decoder == 'struct':
            convert = decode_frame_cdr
        else:
            store = typestore()

            def convert(raw: bytes, t: int) -> CanFrame:
                return _from_message(store.deserialize_cdr(raw, FRAME_TYPE), t)
        messages = reader.messages(connections=conns)
        if use_log:
            return (convert(raw, t)._replace(timestamp=t / 1e9) for _, t, raw in messages)
        return (convert(raw, t) for _, t, raw in messages)

    def read_arrays(self, chunk_size: int = 65536) -> Iterator[FrameArrays]:
        """
        Yield the frames on the topic as :class:`FrameArrays` (columns), in bag order.

        The columnar hot path of bag replay: chunks of ``chunk_size`` rows (the last fewer).
        The same frames, order, time stamps and errors as iterating (InputError for a missing,
        damaged or truncated bag, naming the first unreadable frame), but the Frame messages
        are decoded with numpy straight out of the storage (sqlite3 pages, MCAP chunks)
        instead of one CanFrame each. Bags the direct path does not read (message or file
        compression, overlapping MCAP chunks, ``decoder='rosbags'``) are read frame by frame
        and packed into arrays.
        """
        if chunk_size < 1:
            raise InputError(f'{self.path}: chunk_size must be at least 1, not {chunk_size}')
        reader = self._open()
        try:
            conns = self._connection(reader)
            pieces = self._guarded(lambda: self._array_pieces(reader, conns, chunk_size),
                                   columnar=True)
            yield from _rechunk(pieces, chunk_size)
        finally:
            _close(reader)

    def _array_pieces(self, reader: Any, conns: Optional[list[Any]],
                      chunk_size: int) -> Iterator[bag_storage.ArraysAndError]:
        """Return an iterator of ``(FrameArrays, error)``: direct storage path, else frames."""
        use_log = self.timestamps == 'log'
        direct = self._direct()
        if direct is not None:
            storage, files = direct
            if storage == 'sqlite3':
                return bag_storage.sqlite_arrays(files, self.topic, use_log, chunk_size,
                                                 self._warn, self._recover is not None)
            return bag_storage.mcap_arrays(files, self.topic, use_log, self._warn)
        frames = self._frames(reader, conns)  # counts and raises InputError itself
        return ((a, None) for a in iter_frame_arrays(frames, chunk_size))

    def _frames(self, reader: Any, conns: Optional[list[Any]]) -> Iterator[CanFrame]:
        return self._guarded(lambda: self._messages(reader, conns))

    def _guarded(self, make_items: Callable[[], Iterator[Any]],
                 columnar: bool = False) -> Iterator[Any]:
        """
        Yield the items of ``make_items()``: CanFrames, or ``(FrameArrays, error)`` pairs.

        Counts the frames (``frames_read``); a failure becomes a one-line InputError naming
        the first unreadable frame. After damage (``warnings``) a last warning says how many
        frames were read; so do fewer frames than the bag's count.
        """
        n = 0
        try:
            items = make_items()
            if columnar:
                for arrays, error in items:
                    n += len(arrays)
                    if len(arrays):
                        yield arrays
                    if error is not None:
                        raise error
            else:
                for frame in items:
                    n += 1
                    yield frame
        except InputError:
            raise
        except GeneratorExit:
            raise
        except Exception as err:
            raise InputError(f'{self.path}: unreadable at frame {n + 1} on '
                             f"'{self.topic}': {one_line(err)}") from None
        finally:
            self.frames_read = n
        if self.message_count is not None and n < self.message_count:
            self._warn(f'truncated or damaged bag: {n} of {self.message_count} frames on '
                       f"'{self.topic}' readable")
        elif self.warnings:
            self._warn(f"{n} frames on '{self.topic}' read from the damaged bag")


def _close(reader: Any) -> None:
    """Close a rosbags reader (None: a damaged bag read without one)."""
    if reader is None:
        return
    try:
        reader.close()
    except Exception:  # closing a broken bag must not mask the real error
        pass


def _rechunk(parts: Iterable[FrameArrays], chunk_size: int) -> Iterator[FrameArrays]:
    """
    Yield FrameArrays of exactly ``chunk_size`` rows (the last fewer) from ``parts``.

    An error of ``parts`` comes after the frames read before it, as when iterating.
    """
    held: list[FrameArrays] = []
    count = 0
    try:
        for part in parts:
            held.append(part)
            count += len(part)
            if count >= chunk_size:
                merged = FrameArrays.concatenate(held)
                start = 0
                while count - start >= chunk_size:
                    yield merged.take(slice(start, start + chunk_size))
                    start += chunk_size
                held = [merged.take(slice(start, None))] if start < count else []
                count -= start
    except InputError:
        if count:
            yield FrameArrays.concatenate(held)
        raise
    if count:
        yield FrameArrays.concatenate(held)


register_reader(BagFrameReader, *BAG_SUFFIXES, FOLDER)


def read_bag(path: StrPath, topic: str = DEFAULT_TOPIC, **kwargs: Any) -> BagFrameReader:
    """Return a BagFrameReader (an iterable of CanFrame) over the bag at ``path``."""
    return BagFrameReader(path, topic=topic, **kwargs)


# ---------------------------------------------------------------------------------------------
# Writer
# ---------------------------------------------------------------------------------------------

class BagFrameWriter(FrameWriter):
    """
    Write CAN frames (and optionally other messages) to a new ROS 2 bag.

    ``BagFrameWriter(path, storage='mcap'|'sqlite3', topic='from_can_bus', compress=False)``;
    ``write(frame)`` records a can_msgs/msg/Frame stamped with ``frame.timestamp`` (header
    stamp and bag log time both = receive time). ``add_topic(topic, msgtype)`` +
    ``write_message(topic, msg, t)`` add any other message of the Jazzy typestore
    (``self.types['sensor_msgs/msg/Temperature']``); ``add_topic(..., msgdef=TEXT)`` registers
    a type from its .msg text; ``write_raw`` takes bytes serialised elsewhere (rclpy).
    ``topic=None``: no CAN frame topic (a bag of other messages only).
    ``compress``: zstd chunk compression (MCAP only). A ``path`` ending in ``.mcap`` gives one
    MCAP file: the bag folder is written beside it and its storage file moved into place on
    ``close()``. Use as a context manager, or call ``close()``; ``discard()`` deletes it all.
    """

    def __init__(self, path: StrPath, storage: str = 'mcap', topic: Optional[str] = DEFAULT_TOPIC,
                 frame_id: str = DEFAULT_FRAME_ID, compress: bool = False) -> None:
        from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
        plugins = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise InputError(f'{path}: storage must be one of {", ".join(STORAGES)}, '
                             f'not {storage!r}')
        self.path = Path(path)
        self.single_file = self.path.suffix == '.mcap'
        if self.single_file and storage != 'mcap':
            raise InputError(f'{self.path}: a .mcap file needs storage mcap, not {storage}')
        self._bag_dir = (self.path.with_name(self.path.name + '.partial')
                         if self.single_file else self.path)
        for target in {self.path, self._bag_dir}:
            if target.exists():
                raise InputError(f'{target}: exists already; a bag is never overwritten')
        self.storage = storage
        self.topic = topic
        self.frame_id = frame_id
        self.typestore = typestore()
        self.types = self.typestore.types
        # a rosbags Writer, None once closed (Any: write() and friends expect it open)
        self._writer: Any = Writer(self._bag_dir, version=9, storage_plugin=plugins[storage])
        if compress and storage == 'mcap':
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self._writer.open()
        except OSError as err:
            raise InputError(f'{self.path}: cannot create bag: {err.strerror}') from None
        self._connections: dict[str, Any] = {}  # topic -> rosbags Connection
        # the Frame topic's connection; None for topic=None, when write() must not be called
        self._frames: Any = self.add_topic(topic, FRAME_TYPE) if topic is not None else None
        self.frames_written = 0

    def add_topic(self, topic: str, msgtype: str, msgdef: Optional[str] = None) -> Any:
        """Register ``topic`` of ``msgtype`` (from the typestore, or from .msg text ``msgdef``)."""
        if topic in self._connections:
            return self._connections[topic]
        if msgdef is not None and msgtype not in self.typestore.types:
            from rosbags.typesys import get_types_from_msg
            self.typestore.register(get_types_from_msg(msgdef, msgtype))
        if msgtype not in self.typestore.types:
            raise InputError(f"{self.path}: unknown message type '{msgtype}' for topic "
                             f"'{topic}' (give its .msg text)")
        conn = self._writer.add_connection(topic, msgtype, typestore=self.typestore)
        self._connections[topic] = conn
        return conn

    def write(self, frame: CanFrame) -> None:
        """Record one CanFrame at its receive time."""
        self._writer.write(self._frames, int(round(frame.timestamp * 1e9)),
                           encode_frame_cdr(frame, self.frame_id))
        self.frames_written += 1

    def _connection_of(self, topic: str) -> Any:
        conn = self._connections.get(topic)
        if conn is None:
            raise InputError(f"{self.path}: topic '{topic}' was not added (use add_topic)")
        return conn

    def write_message(self, topic: str, msg: Any, timestamp: float) -> None:
        """Record message object ``msg`` on ``topic`` (added before) at ``timestamp`` s."""
        conn = self._connection_of(topic)
        self._writer.write(conn, int(round(timestamp * 1e9)),
                           self.typestore.serialize_cdr(msg, conn.msgtype))

    def write_raw(self, topic: str, data: bytes, timestamp_ns: int) -> None:
        """Record CDR bytes ``data`` on ``topic`` (added before) at ``timestamp_ns``."""
        self._writer.write(self._connection_of(topic), timestamp_ns, data)

    def close(self) -> None:
        """Finish the bag (writes metadata.yaml and the MCAP summary; moves a single file)."""
        if self._writer is None:
            return
        self._writer.close()
        self._writer = None
        if self.single_file:
            shutil.move(str(self._bag_dir / f'{self._bag_dir.name}.mcap'), str(self.path))
            shutil.rmtree(self._bag_dir)

    def discard(self) -> None:
        """Close and delete everything written (the run that made it failed)."""
        try:
            if self._writer is not None:
                self._writer.close()
        except Exception:  # noqa: BLE001 - the output is deleted anyway
            pass
        self._writer = None
        shutil.rmtree(self._bag_dir, ignore_errors=True)
        if self.single_file:
            self.path.unlink(missing_ok=True)


def write_bag(path: StrPath, frames: Iterable[CanFrame], storage: str = 'mcap',
              topic: str = DEFAULT_TOPIC) -> int:
    """Write an iterable of CanFrame to a new bag at ``path``; return the frame count."""
    with BagFrameWriter(path, storage=storage, topic=topic) as writer:
        return writer.write_frames(frames)


# ---------------------------------------------------------------------------------------------
# Thermocouple topics beside the CAN frames
# ---------------------------------------------------------------------------------------------

TEMPERATURE_TYPE = 'sensor_msgs/msg/Temperature'


def _storage_paths(path: Path) -> list[Path]:
    """Return what rosbags' AnyReader opens: a bag folder, or its storage files."""
    if path.is_dir() and not (path / 'metadata.yaml').exists():
        return sorted(p for p in path.iterdir() if p.suffix in BAG_SUFFIXES)
    return [path]


def read_thermocouples(path: StrPath,
                       pattern: str = THERMOCOUPLE_PATTERN) -> list[Measurement]:
    """
    Return the drum thermocouple Measurements recorded in the bag at ``path``, time-sorted.

    Topics of ``sensor_msgs/msg/Temperature`` whose name fits ``pattern`` (with or without the
    leading slash, :func:`~brake_monitor.sources.topics.thermocouple_sensor`) become
    ``drum_temperature_c.<group>_<k>`` (deg C) stamped with the header stamp (the bag's log
    time when the stamp is zero), source address None. Non-finite readings are skipped; a bag
    without such topics gives an empty list. ValueError: a pattern without ``<group>``;
    InputError: the bag cannot be read.
    """
    import math

    from rosbags.highlevel import AnyReader
    bag = Path(path)
    out: list[Measurement] = []
    try:
        with AnyReader(_storage_paths(bag)) as reader:
            sensors: dict[int, str] = {}
            for conn in reader.connections:
                name = thermocouple_sensor(conn.topic, pattern)
                if name is not None and conn.msgtype == TEMPERATURE_TYPE:
                    sensors[conn.id] = DRUM_TEMPERATURE_PREFIX + name
            conns = [c for c in reader.connections if c.id in sensors]
            if not conns:
                return out
            for conn, t_ns, raw in reader.messages(connections=conns):
                msg: Any = reader.deserialize(raw, conn.msgtype)
                value = float(msg.temperature)
                if not math.isfinite(value):
                    continue
                stamp = msg.header.stamp
                t = stamp.sec + stamp.nanosec * 1e-9 if stamp.sec or stamp.nanosec \
                    else t_ns * 1e-9
                out.append(Measurement(t, sensors[conn.id], value, None))
    except (InputError, ValueError):
        raise
    except Exception as err:  # rosbags / storage errors
        raise InputError(f'{bag}: cannot read thermocouple topics: {one_line(err)}') from None
    out.sort(key=lambda m: (m.timestamp, m.name))
    return out
