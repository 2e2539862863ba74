# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The FrameReader base (iteration, read_arrays, with) and the reader registry by suffix."""

from brake_monitor.errors import InputError
from brake_monitor.frames import CanFrame
from brake_monitor.sources import base, open_frame_source
from brake_monitor.sources.bag import BagFrameReader, write_bag
from brake_monitor.sources.base import FrameReader, reader_class, register_reader
from brake_monitor.sources.live import LiveFrameSource
from brake_monitor.sources.logfile import LogFrameReader, write_candump
from brake_monitor.sources.replay import PacedReplay
import pytest


def frames(n, t0=1_700_000_000.0):
    return [CanFrame(t0 + i * 0.01, 0x18FEF100 + (i & 3), True, bytes([i & 0xFF] * 8), 8,
                     channel='can0') for i in range(n)]


class ListReader(FrameReader):
    """A reader of a list, for a made-up suffix: iteration is all a reader must write."""

    def __init__(self, path, fail_after=None):
        self.path = path
        self.fail_after = fail_after
        self.closed = False

    def __iter__(self):
        for i, frame in enumerate(frames(10)):
            if i == self.fail_after:
                raise InputError(f'{self.path}: unreadable at frame {i + 1}')
            yield frame

    def close(self):
        self.closed = True


def test_every_reader_is_a_frame_reader():
    for cls in (BagFrameReader, LogFrameReader, LiveFrameSource, PacedReplay):
        assert issubclass(cls, FrameReader), cls
    with pytest.raises(TypeError):
        FrameReader()  # abstract: __iter__ is missing


def test_paths_go_to_the_registered_reader(tmp_path):
    bag = tmp_path / 'bag'
    write_bag(bag, frames(5))
    (mcap,) = bag.glob('*.mcap')
    write_candump(tmp_path / 'a.LOG', frames(5))
    (tmp_path / 'empty').mkdir()
    assert reader_class(bag) is reader_class(mcap) is BagFrameReader
    assert reader_class(tmp_path / 'a.LOG') is LogFrameReader  # suffixes case-insensitive
    assert reader_class(tmp_path / 'empty') is LogFrameReader  # not a bag folder
    with pytest.raises(InputError, match='is a directory, not a log file or ROS 2 bag'):
        open_frame_source(tmp_path / 'empty')
    assert isinstance(open_frame_source(tmp_path / 'a.LOG'), LogFrameReader)


def test_one_registration_adds_a_format(tmp_path, monkeypatch):
    monkeypatch.setattr(base, '_READERS', dict(base._READERS))  # undone after the test
    path = tmp_path / 'trace.xyz'
    path.write_text('')
    with pytest.raises(InputError, match='unknown log format'):
        open_frame_source(path)  # the log reader's verdict on an unknown suffix
    assert register_reader(ListReader, '.XYZ') is ListReader
    reader = open_frame_source(path, fail_after=None)
    assert isinstance(reader, ListReader) and list(reader) == frames(10)


def test_per_kind_options_reach_only_their_reader(tmp_path):
    bag = tmp_path / 'bag'
    write_bag(bag, frames(5), topic='can_rx')
    write_candump(tmp_path / 'a.log', frames(5))
    kinds = {'bag_options': {'topic': 'can_rx'}, 'log_options': {'strict': True}}
    assert open_frame_source(bag, **kinds).topic == 'can_rx'
    assert open_frame_source(tmp_path / 'a.log', **kinds).strict is True


@pytest.mark.parametrize('chunk_size', [1, 3, 10, 65536])
def test_default_read_arrays_packs_the_iterated_frames(tmp_path, chunk_size):
    path = tmp_path / 'a.log'
    write_candump(path, frames(10))
    reader = LogFrameReader(path)
    chunks = list(reader.read_arrays(chunk_size))
    assert [len(c) for c in chunks[:-1]] == [chunk_size] * (len(chunks) - 1)
    assert [f for c in chunks for f in c.to_frames()] == list(LogFrameReader(path))
    assert reader.frames == 10


def test_default_read_arrays_raises_after_the_frames_before_the_error():
    got = []
    with pytest.raises(InputError, match='unreadable at frame 7'):
        for chunk in ListReader('x.lst', fail_after=6).read_arrays(4):
            got.extend(chunk.to_frames())
    assert got == frames(6)


def test_with_closes_the_reader():
    with ListReader('x.lst') as reader:
        assert not reader.closed
    assert reader.closed
    paced = PacedReplay(ListReader('x.lst'), speed=0)
    with paced:
        pass
    assert paced.source.closed and paced.stop.is_set()


def test_counters_have_defaults_for_every_reader(tmp_path):
    bag = tmp_path / 'bag'
    write_bag(bag, frames(5))
    reader = BagFrameReader(bag)
    assert (reader.format, reader.malformed, reader.timed) == ('ROS 2 bag', 0, True)
    list(reader)
    assert reader.message_count == 5
    path = tmp_path / 'a.log'
    path.write_text('(1.0) can0 18FEF100#0011223344556677\ngarbage\n')
    log = LogFrameReader(path)
    assert log.message_count is None
    list(log)
    assert (log.format, log.malformed, log.malformed_examples[0][0]) == ('candump', 1, 2)
