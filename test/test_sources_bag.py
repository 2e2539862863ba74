# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""ROS 2 bag source: real sqlite3 and MCAP bags written with rosbags, read back three ways."""

from brake_monitor.errors import InputError
from brake_monitor.frames import CanFrame
from brake_monitor.sources import open_frame_source
from brake_monitor.sources.bag import BagFrameReader, BagFrameWriter, decode_frame_cdr
from brake_monitor.sources.bag import encode_frame_cdr, FRAME_TYPE, typestore, write_bag
import numpy as np
import pytest

STORAGES = ('sqlite3', 'mcap')


def sample_frames(n=300, t0=1_700_000_000.123456):
    """Return frames covering every flag combination the Frame message carries."""
    frames = []
    for i in range(n):
        ts = t0 + i * 0.0013
        kind = i % 6
        if kind == 0:
            frames.append(CanFrame(ts, 0x0CF00400 | (i & 0xFF), True,
                                   bytes((i + k) & 0xFF for k in range(8)), 8, False, False,
                                   'can'))
        elif kind == 1:
            frames.append(CanFrame(ts, 0x123, False, bytes([i & 0xFF, 1, 2]), 3, False, False,
                                   'can'))
        elif kind == 2:  # bus-off error frame: error class 0x40 in the id
            frames.append(CanFrame(ts, 0x40, True, bytes(8), 8, True, False, 'can'))
        elif kind == 3:  # remote request with a DLC but no data
            frames.append(CanFrame(ts, 0x18EA00FE, True, b'', 3, False, True, 'can'))
        elif kind == 4:  # empty data frame
            frames.append(CanFrame(ts, 0x18FEF100, True, b'', 0, False, False, 'can'))
        else:
            frames.append(CanFrame(ts, 0x1FFFFFFF, True, b'\xff' * 8, 8, False, False, 'can'))
    return frames


def assert_same(got, want):
    """Compare frames; epoch times in a double resolve ~0.24 us, so 1 us tolerance."""
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g.timestamp == pytest.approx(w.timestamp, abs=1e-6)
        assert g._replace(timestamp=0.0) == w._replace(timestamp=0.0)


@pytest.fixture(params=STORAGES)
def storage(request):
    return request.param


def test_round_trip_struct_and_rosbags_decoders(tmp_path, storage):
    frames = sample_frames()
    bag = tmp_path / 'bag'
    assert write_bag(bag, frames, storage=storage) == len(frames)
    assert (bag / 'metadata.yaml').exists()
    fast = list(BagFrameReader(bag))
    generic = list(BagFrameReader(bag, decoder='rosbags'))
    assert_same(fast, frames)
    assert fast == generic  # hand-written CDR decoding agrees with rosbags' deserializer


def test_storage_file_directly_and_factory(tmp_path, storage):
    frames = sample_frames(30)
    bag = tmp_path / 'bag'
    write_bag(bag, frames, storage=storage)
    (storage_file,) = [p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3')]
    assert_same(list(open_frame_source(storage_file)), frames)
    assert isinstance(open_frame_source(bag), BagFrameReader)
    # a recorder killed before writing metadata.yaml leaves the storage file alone
    (bag / 'metadata.yaml').unlink()
    assert_same(list(BagFrameReader(bag)), frames)


def test_header_stamp_and_log_time_are_receive_time(tmp_path):
    from rosbags.rosbag2 import Reader
    frames = sample_frames(20)
    bag = tmp_path / 'bag'
    write_bag(bag, frames, storage='mcap')
    store = typestore()
    with Reader(bag) as reader:
        for (conn, log_ns, raw), frame in zip(reader.messages(), frames):
            msg = store.deserialize_cdr(raw, conn.msgtype)
            stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            assert stamp_ns == log_ns == round(frame.timestamp * 1e9)
            assert msg.header.frame_id == 'can'
            assert conn.topic == 'from_can_bus' and conn.msgtype == FRAME_TYPE
    by_log = list(BagFrameReader(bag, timestamps='log'))
    assert_same(by_log, frames)


def test_mcap_cross_check_with_independent_reader(tmp_path):
    """The mcap + mcap_ros2 packages (not rosbags) decode the same frames from our MCAP."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    frames = sample_frames(120)
    bag = tmp_path / 'bag'
    write_bag(bag, frames, storage='mcap')
    (mcap_file,) = bag.glob('*.mcap')
    got = []
    with open(mcap_file, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            assert schema.name == FRAME_TYPE and channel.topic == 'from_can_bus'
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            assert message.log_time == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            data = b'' if msg.is_rtr else bytes(msg.data)[:msg.dlc]
            got.append(CanFrame(stamp, msg.id, msg.is_extended, data, msg.dlc, msg.is_error,
                                msg.is_rtr, msg.header.frame_id))
    assert_same(got, frames)


def test_extra_topics_for_the_simulator(tmp_path, storage):
    from rosbags.highlevel import AnyReader
    bag = tmp_path / 'bag'
    with BagFrameWriter(bag, storage=storage, topic='can/raw') as writer:
        T = writer.types
        writer.add_topic('brake/drum_temperature', 'sensor_msgs/msg/Temperature')
        for i, frame in enumerate(sample_frames(10)):
            writer.write(frame)
            stamp = T['builtin_interfaces/msg/Time'](sec=1_700_000_000 + i, nanosec=5)
            msg = T['sensor_msgs/msg/Temperature'](
                header=T['std_msgs/msg/Header'](stamp=stamp, frame_id='drum_1'),
                temperature=100.0 + i, variance=0.0)
            writer.write_message('brake/drum_temperature', msg, 1_700_000_000 + i + 5e-9)
    with AnyReader([bag]) as reader:
        temps = [reader.deserialize(raw, c.msgtype).temperature
                 for c, _, raw in reader.messages()
                 if c.topic == 'brake/drum_temperature']
    assert temps == [100.0 + i for i in range(10)]
    assert len(list(BagFrameReader(bag, topic='can/raw'))) == 10
    with pytest.raises(InputError, match="no topic 'from_can_bus'.*can/raw"):
        list(BagFrameReader(bag))


def test_big_endian_cdr_decodes():
    store = typestore()
    frame = sample_frames(1)[0]
    msg = store.deserialize_cdr(encode_frame_cdr(frame), FRAME_TYPE)
    raw_be = bytes(store.serialize_cdr(msg, FRAME_TYPE, little_endian=False))
    assert raw_be[1] == 0  # CDR_BE
    assert decode_frame_cdr(raw_be) == decode_frame_cdr(encode_frame_cdr(frame))


def test_encoder_matches_rosbags_serializer():
    store = typestore()
    T = store.types
    for frame in sample_frames(12):
        ns = round(frame.timestamp * 1e9)
        msg = T[FRAME_TYPE](
            header=T['std_msgs/msg/Header'](
                stamp=T['builtin_interfaces/msg/Time'](sec=ns // 10**9, nanosec=ns % 10**9),
                frame_id='can'),
            id=frame.arbitration_id, is_rtr=frame.is_remote, is_extended=frame.is_extended,
            is_error=frame.is_error, dlc=frame.dlc,
            data=np.frombuffer(frame.data.ljust(8, b'\0'), dtype=np.uint8))
        assert encode_frame_cdr(frame) == bytes(store.serialize_cdr(msg, FRAME_TYPE))


# --- bad bags: one-line InputError naming the bag --------------------------------------------

def test_missing_bag():
    with pytest.raises(InputError, match='no such bag'):
        BagFrameReader('/nonexistent/bag')


def test_topic_of_wrong_type(tmp_path, storage):
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = typestore()
    bag = tmp_path / 'bag'
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(bag, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection('from_can_bus', 'std_msgs/msg/String', typestore=store)
        msg = store.types['std_msgs/msg/String'](data='not a frame')
        writer.write(conn, 1, store.serialize_cdr(msg, 'std_msgs/msg/String'))
    with pytest.raises(InputError) as err:
        list(BagFrameReader(bag))
    text = str(err.value)
    assert str(bag) in text and 'std_msgs/msg/String' in text and FRAME_TYPE in text
    assert '\n' not in text


def test_truncated_bag(tmp_path, storage):
    """A truncated bag is read up to the damage; one-line warnings name the bag."""
    bag = tmp_path / 'bag'
    frames = sample_frames(3000)
    write_bag(bag, frames, storage=storage)
    (data,) = [p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3')]
    size = data.stat().st_size
    with open(data, 'r+b') as f:
        f.truncate(size // 2)
    reader = BagFrameReader(bag)
    got = list(reader)
    assert 0 < len(got) < len(frames)
    assert_same(got, frames[:len(got)])
    assert any('truncated' in w for w in reader.warnings)
    assert all(w.startswith(str(bag)) and '\n' not in w for w in reader.warnings)


def test_message_that_is_not_a_frame(tmp_path, storage):
    """A Frame-typed topic whose bytes are cut short names the frame number."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    bag = tmp_path / 'bag'
    good = encode_frame_cdr(sample_frames(1)[0])
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(bag, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection('from_can_bus', FRAME_TYPE, typestore=typestore())
        writer.write(conn, 1, good)
        writer.write(conn, 2, good[:20])
    for decoder in ('struct', 'rosbags'):
        with pytest.raises(InputError, match='unreadable at frame 2'):
            list(BagFrameReader(bag, decoder=decoder))
    # one decoding loop for both storages: the same reason, frame by frame and in columns
    with pytest.raises(InputError, match='frame 2 .*message of 20 bytes is too short for a Frame'):
        list(BagFrameReader(bag))
    with pytest.raises(InputError, match='frame 2 .*message of 20 bytes'):
        list(BagFrameReader(bag).read_arrays())


def test_not_a_bag_directory(tmp_path):
    (tmp_path / 'x.txt').write_text('hello')
    with pytest.raises(InputError):
        list(BagFrameReader(tmp_path))


def test_writer_refuses_to_overwrite(tmp_path):
    bag = tmp_path / 'bag'
    write_bag(bag, sample_frames(3))
    with pytest.raises(InputError, match='exists already'):
        BagFrameWriter(bag)
    with pytest.raises(InputError, match='storage'):
        BagFrameWriter(tmp_path / 'other', storage='rosbag1')


# --- MCAP written by the independent mcap_ros2 writer: chunk compression and order ----------

def write_mcap_ros2(path, frames, compression, chunk_size, log_times=None, frame_ids=None):
    """Write Frames with mcap_ros2 (not rosbags): its own CDR encoder and chunking."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer
    msgdef, _ = typestore().generate_msgdef(FRAME_TYPE, ros_version=2)
    with open(path, 'wb') as f:
        writer = Writer(f, chunk_size=chunk_size, compression=getattr(CompressionType,
                                                                      compression))
        schema = writer.register_msgdef(FRAME_TYPE, msgdef)
        for i, frame in enumerate(frames):
            ns = round(frame.timestamp * 1e9)
            msg = {'header': {'stamp': {'sec': ns // 10**9, 'nanosec': ns % 10**9},
                              'frame_id': 'can0' if frame_ids is None else frame_ids[i]},
                   'id': frame.arbitration_id, 'is_rtr': frame.is_remote,
                   'is_extended': frame.is_extended, 'is_error': frame.is_error,
                   'dlc': frame.dlc, 'data': list(frame.data.ljust(8, b'\0'))}
            t = ns if log_times is None else log_times[i]
            writer.write_message('from_can_bus', schema, msg, log_time=t, publish_time=t)
        writer.finish()


@pytest.mark.parametrize('compression', ['NONE', 'ZSTD', 'LZ4'])
def test_mcap_from_mcap_ros2_writer(tmp_path, compression):
    frames = [f._replace(channel='can0') for f in sample_frames(600)]
    path = tmp_path / 'other_tool.mcap'
    write_mcap_ros2(path, frames, compression, chunk_size=4000)  # many chunks
    fast = list(BagFrameReader(path))
    assert_same(fast, frames)
    assert fast == list(BagFrameReader(path, decoder='rosbags'))


def test_mcap_out_of_order_matches_rosbags_order(tmp_path):
    """Overlapping chunks fall back to rosbags; disorder inside a chunk is sorted."""
    from brake_monitor.sources.bag_storage import mcap_in_order
    frames = [f._replace(channel='can0') for f in sample_frames(400)]
    base = [round(f.timestamp * 1e9) for f in frames]
    swapped = base[:]
    for i in range(0, 398, 7):  # neighbours swapped: disorder inside chunks
        swapped[i], swapped[i + 1] = swapped[i + 1], swapped[i]
    late = base[:]
    late[300] = base[10] + 1  # one message logged long after: chunks overlap
    for name, log_times, chunk in (('inside', swapped, 10**6), ('overlap', late, 3000)):
        path = tmp_path / f'{name}.mcap'
        write_mcap_ros2(path, frames, 'NONE', chunk_size=chunk, log_times=log_times)
        assert mcap_in_order(path) == (name == 'inside')
        for mode in ('header', 'log'):
            fast = list(BagFrameReader(path, timestamps=mode))
            assert fast == list(BagFrameReader(path, timestamps=mode, decoder='rosbags'))
            assert arrays_frames(BagFrameReader(path, timestamps=mode), 97) == fast
        by_log = [f.timestamp for f in BagFrameReader(path, timestamps='log')]
        assert by_log == sorted(by_log)


@pytest.mark.parametrize('mode', ['STORAGE', 'MESSAGE', 'FILE'])
def test_rosbags_compressed_bags(tmp_path, mode):
    """Storage (zstd MCAP chunks) is read directly; message/file compression via rosbags."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from brake_monitor.sources.bag_storage import storage_files
    frames = sample_frames(500)
    bag = tmp_path / 'bag'
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(getattr(CompressionMode, mode), CompressionFormat.ZSTD)
    writer.open()
    conn = writer.add_connection('from_can_bus', FRAME_TYPE, typestore=typestore())
    for frame in frames:
        writer.write(conn, round(frame.timestamp * 1e9), encode_frame_cdr(frame))
    writer.close()
    assert (storage_files(bag) is not None) == (mode == 'STORAGE')
    assert_same(list(BagFrameReader(bag)), frames)
    assert arrays_frames(BagFrameReader(bag), 128) == list(BagFrameReader(bag))


# --- columnar reading: read_arrays gives the frames iteration gives ---------------------------

def arrays_frames(reader, chunk_size=65536):
    """Return the frames of ``reader.read_arrays(chunk_size)`` as CanFrames, checking chunks."""
    chunks = list(reader.read_arrays(chunk_size))
    assert all(len(c) == chunk_size for c in chunks[:-1]) and all(len(c) for c in chunks)
    for c in chunks:
        assert c.data.shape == (len(c), 8) and c.arbitration_id.dtype == np.uint32
    return [f for c in chunks for f in c.to_frames()]


@pytest.mark.parametrize('mode', ['header', 'log'])
def test_read_arrays_equals_iteration(tmp_path, storage, mode):
    frames = sample_frames(3000)  # every flag combination; runs of equal records (MCAP)
    bag = tmp_path / 'bag'
    write_bag(bag, frames, storage=storage)
    want = list(BagFrameReader(bag, timestamps=mode))
    for chunk_size in (1, 7, 1000, 65536):
        assert arrays_frames(BagFrameReader(bag, timestamps=mode), chunk_size) == want
    reader = BagFrameReader(bag)
    sum(map(len, reader.read_arrays()))
    assert reader.frames_read == len(frames)
    with pytest.raises(InputError, match='chunk_size'):
        list(reader.read_arrays(0))


def test_read_arrays_interleaved_topics(tmp_path, storage):
    """Frames between other messages (the simulator's bags): the scan skips the others."""
    bag = tmp_path / 'bag'
    frames = sample_frames(700)
    with BagFrameWriter(bag, storage=storage) as writer:
        T = writer.types
        writer.add_topic('brake/drum_temperature', 'sensor_msgs/msg/Temperature')
        for i, frame in enumerate(frames):
            writer.write(frame)
            if i % 5 == 0 or 300 < i < 320:  # short runs, and a stretch of alternation
                stamp = T['builtin_interfaces/msg/Time'](sec=1_700_000_000 + i, nanosec=5)
                msg = T['sensor_msgs/msg/Temperature'](
                    header=T['std_msgs/msg/Header'](stamp=stamp, frame_id='drum_' * (i % 4)),
                    temperature=100.0 + i, variance=0.0)
                writer.write_message('brake/drum_temperature', msg, frame.timestamp)
    assert arrays_frames(BagFrameReader(bag)) == list(BagFrameReader(bag)) == \
        list(BagFrameReader(bag, decoder='rosbags'))


def test_read_arrays_bundled_field_test_bag():
    """The bundled simulator bag (bags/steep_short, zstd MCAP, 9 topics) reads the same."""
    from conftest import ROOT
    bag = ROOT / 'bags' / 'steep_short'
    if not bag.is_dir():
        pytest.skip(f'{bag} is absent')
    want = list(BagFrameReader(bag))
    assert len(want) > 10000
    assert arrays_frames(BagFrameReader(bag)) == want


@pytest.mark.parametrize('compression', ['NONE', 'ZSTD', 'LZ4'])
def test_read_arrays_mcap_ros2_writer(tmp_path, compression):
    """Another tool's MCAP: chunking, compression, and frame_ids of several lengths."""
    frames = sample_frames(600)
    ids = [('can0', 'vcan12', 'x', 'can')[i % 7 % 4] for i in range(len(frames))]
    frames = [f._replace(channel=c) for f, c in zip(frames, ids)]
    path = tmp_path / 'other_tool.mcap'
    write_mcap_ros2(path, frames, compression, chunk_size=4000, frame_ids=ids)
    got = arrays_frames(BagFrameReader(path))
    assert got == list(BagFrameReader(path)) == list(BagFrameReader(path, decoder='rosbags'))
    assert_same(got, frames)


def test_cdr_arrays_big_endian_and_mixed():
    """Big- and little-endian messages, frame_ids of several lengths, in one batch."""
    from brake_monitor.sources.frame_cdr import cdr_frame_arrays
    store = typestore()
    raws = []
    for i, frame in enumerate(sample_frames(24)):
        msg = store.deserialize_cdr(encode_frame_cdr(frame, ('can', 'can1', 'c')[i % 3]),
                                    FRAME_TYPE)
        raws.append(bytes(store.serialize_cdr(msg, FRAME_TYPE, little_endian=bool(i % 2))))
    assert {r[1] for r in raws} == {0, 1}
    size = max(map(len, raws))
    rows = np.frombuffer(b''.join(r.ljust(size, b'\0') for r in raws), np.uint8)
    arrays, bad = cdr_frame_arrays(rows.reshape(len(raws), size), np.arange(len(raws)), False)
    assert bad is None
    assert arrays.to_frames() == [decode_frame_cdr(r) for r in raws]


def test_read_arrays_errors(tmp_path, storage):
    """The same one-line InputErrors as iterating, after the frames before the bad one."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    bag = tmp_path / 'bag'
    write_bag(bag, sample_frames(3000), storage=storage)
    (data,) = [p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3')]
    with open(data, 'r+b') as f:
        f.truncate(data.stat().st_size // 2)
    columns = BagFrameReader(bag)
    got = [f for chunk in columns.read_arrays(100) for f in chunk.to_frames()]
    frames = BagFrameReader(bag)
    assert got == list(frames) and got  # read up to the damage, as iterating
    assert columns.warnings == frames.warnings and columns.warnings

    bad = tmp_path / 'bad'
    good = encode_frame_cdr(sample_frames(1)[0])
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(bad, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection('from_can_bus', FRAME_TYPE, typestore=typestore())
        for t in range(1, 6):
            writer.write(conn, t, good)
        writer.write(conn, 6, good[:20])
        writer.write(conn, 7, good)
    got = []
    with pytest.raises(InputError, match='unreadable at frame 6'):
        for chunk in BagFrameReader(bad).read_arrays(2):
            got.extend(chunk.to_frames())
    assert got == [decode_frame_cdr(good)] * 5  # every frame before the bad message
