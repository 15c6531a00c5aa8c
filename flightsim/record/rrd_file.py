"""The framing of a Rerun ``.rrd`` file, enough to find where a cut-short file's last complete message ends.

An ``.rrd`` file (rerun-sdk 0.41, "RRF2") is a 12-byte header (the magic ``RRF2``, the writer's version,
the encoding options), then messages, each a 16-byte header (kind and payload length, two little-endian
uint64) and its payload; a file its writer finished ends with a message of kind 0 (its footer, the manifest)
and a 32-byte trailer holding ``RRF2FOOT`` at byte 20. A process that dies, or a disk that fills,
mid-message leaves a file that Rerun's reader refuses whole ("exceeds file size"); cut at the end of its
last complete message, it reads back every message before. A file that does not start with the magic is
left alone.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path

MAGIC = b"RRF2"
FILE_HEADER_BYTES = 12
MESSAGE_HEADER_BYTES = 16
TRAILER_BYTES = 32
TRAILER_MAGIC = b"RRF2FOOT"


@dataclass(frozen=True)
class RrdExtent:
    """``complete``: the bytes up to the end of the last complete message; ``size``: the file's length;
    ``messages``: the complete messages. ``size > complete`` when the file was cut short."""

    complete: int
    size: int
    messages: int

    @property
    def truncated(self) -> bool:
        return self.size > self.complete


def scan(path: Path) -> RrdExtent | None:
    """The extent of an ``.rrd`` file's complete messages; None when it does not start as one (too short for
    the header, another magic)."""
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        if f.read(4) != MAGIC or size < FILE_HEADER_BYTES:
            return None
        offset, messages = FILE_HEADER_BYTES, 0
        while offset + MESSAGE_HEADER_BYTES <= size:
            f.seek(offset)
            _, length = struct.unpack("<QQ", f.read(MESSAGE_HEADER_BYTES))
            end = offset + MESSAGE_HEADER_BYTES + length
            if end > size:
                break
            offset, messages = end, messages + 1
        if size - offset == TRAILER_BYTES:
            f.seek(offset)
            if f.read(TRAILER_BYTES)[20:28] == TRAILER_MAGIC:
                offset = size  # a finished file's trailer
    return RrdExtent(offset, size, messages)


def cut_to_complete(path: Path) -> int:
    """Truncate a cut-short ``.rrd`` file in place to its last complete message; returns the bytes dropped
    (0 when it is whole or not an ``.rrd`` file). On a full disk this frees the partial message's blocks."""
    extent = scan(path)
    if extent is None or not extent.truncated:
        return 0
    os.truncate(path, extent.complete)
    return extent.size - extent.complete


def copy_complete(path: Path, dest: Path) -> RrdExtent | None:
    """Copy the complete messages of ``path`` to ``dest`` (the file itself untouched); the extent, or None
    for a file that is not an ``.rrd``."""
    extent = scan(path)
    if extent is None:
        return None
    with open(path, "rb") as src, open(dest, "wb") as out:
        left = extent.complete
        while left > 0:
            chunk = src.read(min(left, 1 << 20))
            if not chunk:
                break
            out.write(chunk)
            left -= len(chunk)
    return extent
