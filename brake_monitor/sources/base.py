# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Pieces shared by the frame sources and writers."""


def one_line(err):
    """Return ``'ExceptionType: first line of message'`` for an error message."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0] if text else ''}".rstrip(': ')


class FrameWriter:
    """Base of the frame writers: ``write(frame)`` (subclass), ``write_frames``, ``with``."""

    frames_written = 0

    def write(self, frame):
        """Record one CanFrame."""
        raise NotImplementedError

    def close(self):
        """Finish the file."""

    def write_frames(self, frames):
        """Record every CanFrame of an iterable; return how many were written."""
        n = self.frames_written
        for frame in frames:
            self.write(frame)
        return self.frames_written - n

    def __enter__(self):
        """Return self."""
        return self

    def __exit__(self, exc_type, exc, tb):
        """Close the file."""
        self.close()
