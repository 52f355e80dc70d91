"""sensor_msgs/JointState as CDR bytes, without building a message object; no rclpy.

The loop topics are JointStates (flexlink_common.topics). Building a JointState object costs
~8 µs in Python and rclpy's publish of it ~6 µs more; these bytes cost ~2 µs to build and
~3 µs to publish as a serialized message (measured in the README). Subscriptions created
with ``raw=True`` hand the same bytes to :func:`decode_joint_state`.

The encoding is what rmw_fastrtps writes (tested against rclpy.serialization): a 4-byte
encapsulation header (CDR, little endian: 00 01 00 00), then the fields in order, each
aligned to its own size counted from the end of that header (XCDR1 / plain CDR):

    header.stamp.sec int32, header.stamp.nanosec uint32, header.frame_id string,
    name sequence<string>, position / velocity / effort sequence<float64>

A string is uint32 length (with its NUL), the bytes, NUL; a sequence is uint32 count, then
the elements (doubles aligned to 8).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_HEADER = len(ENCAPSULATION)


class CdrError(ValueError):
    """Bytes that are not a little-endian CDR JointState."""


def _string(out: bytearray, s: str) -> None:
    b = s.encode("utf-8") + b"\x00"
    _pad(out, 4)
    out += _U32.pack(len(b))
    out += b


def _pad(out: bytearray, align: int) -> None:
    n = (len(out) - _HEADER) % align
    if n:
        out += b"\x00" * (align - n)


def _doubles(out: bytearray, values: Sequence[float]) -> None:
    _pad(out, 4)
    out += _U32.pack(len(values))
    if values:
        _pad(out, 8)
        out += struct.pack(f"<{len(values)}d", *values)


@dataclass(frozen=True)
class JointStateLayout:
    """The constant part of a JointState (frame, names, how many values in each array):
    :meth:`encode` then only packs the stamp and the values."""

    frame_id: str
    names: tuple[str, ...]
    n_position: int
    n_velocity: int
    n_effort: int

    def __post_init__(self) -> None:
        out = bytearray(ENCAPSULATION)
        out += b"\x00" * _STAMP.size
        _string(out, self.frame_id)
        _pad(out, 4)
        out += _U32.pack(len(self.names))
        for n in self.names:
            _string(out, n)
        prefix = bytes(out)
        # the arrays: their counts and padding depend only on the lengths above
        fmt, tail = ["<"], len(prefix)
        for count in (self.n_position, self.n_velocity, self.n_effort):
            pad = (-(tail - _HEADER)) % 4
            fmt.append(f"{pad}xI")
            tail += pad + 4
            if count:
                pad = (-(tail - _HEADER)) % 8
                fmt.append(f"{pad}x{count}d")
                tail += pad + 8 * count
        object.__setattr__(self, "_prefix", prefix)
        object.__setattr__(self, "_values", struct.Struct("".join(fmt)))
        object.__setattr__(self, "_counts", (self.n_position, self.n_velocity, self.n_effort))

    def encode(self, t_ns: int, values: Sequence[float]) -> bytes:
        """CDR bytes of the JointState stamped t_ns with position + velocity + effort =
        values (in that order)."""
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        p, v, e = self._counts  # type: ignore[attr-defined]
        out = bytearray(self._prefix)  # type: ignore[attr-defined]
        _STAMP.pack_into(out, _HEADER, sec, nanosec)
        vals = list(map(float, values))
        if len(vals) != p + v + e:
            raise ValueError(f"JointState layout takes {p + v + e} values, got {len(vals)}")
        return bytes(out) + self._values.pack(  # type: ignore[attr-defined]
            p, *vals[:p], v, *vals[p:p + v], e, *vals[p + v:])

    def decode(self, data: bytes) -> tuple[int, tuple[float, ...]] | None:
        """(t_ns, position + velocity + effort) of bytes of exactly this layout, or None
        (then :func:`decode_joint_state` says what they are)."""
        prefix: bytes = self._prefix  # type: ignore[attr-defined]
        values: struct.Struct = self._values  # type: ignore[attr-defined]
        n = len(prefix)
        # padding bytes are not compared (rmw leaves them uninitialized)
        if len(data) < n + values.size or data[:2] != prefix[:2] \
                or data[_HEADER + _STAMP.size:n] != prefix[_HEADER + _STAMP.size:]:
            return None
        sec, nanosec = _STAMP.unpack_from(data, _HEADER)
        got = values.unpack_from(data, n)
        p, v, e = self._counts  # type: ignore[attr-defined]
        if (got[0], got[1 + p], got[2 + p + v]) != (p, v, e):
            return None
        return sec * 1_000_000_000 + nanosec, got[1:1 + p] + got[2 + p:2 + p + v] + got[3 + p + v:]


def encode_joint_state(t_ns: int, frame_id: str, names: Sequence[str],
                       position: Sequence[float] = (), velocity: Sequence[float] = (),
                       effort: Sequence[float] = ()) -> bytes:
    """CDR bytes of one JointState (any layout)."""
    layout = JointStateLayout(frame_id, tuple(names), len(position), len(velocity),
                              len(effort))
    return layout.encode(t_ns, [*position, *velocity, *effort])


def stamp_ns(data: bytes) -> int:
    """The header stamp (ns) of CDR JointState bytes."""
    if len(data) < _HEADER + _STAMP.size or data[:2] != ENCAPSULATION[:2]:
        raise CdrError(f"not CDR JointState bytes ({len(data)} bytes)")
    sec, nanosec = _STAMP.unpack_from(data, _HEADER)
    return sec * 1_000_000_000 + nanosec


@dataclass(frozen=True)
class DecodedJointState:
    t_ns: int
    frame_id: str
    name: list[str]
    position: list[float]
    velocity: list[float]
    effort: list[float]


def decode_joint_state(data: bytes) -> DecodedJointState:
    """The fields of a CDR JointState; anything malformed raises CdrError."""
    data = bytes(data)
    if data[:2] != ENCAPSULATION[:2]:
        raise CdrError(f"not little-endian CDR (encapsulation {data[:4].hex()})")
    pos = _HEADER

    def align(n: int) -> None:
        nonlocal pos
        pos += (-(pos - _HEADER)) % n

    def u32() -> int:
        nonlocal pos
        align(4)
        if pos + 4 > len(data):
            raise CdrError("JointState bytes end early")
        (v,) = _U32.unpack_from(data, pos)
        pos += 4
        return v

    def string() -> str:
        nonlocal pos
        n = u32()
        if n < 1 or pos + n > len(data) or data[pos + n - 1] != 0:
            raise CdrError("bad string in JointState bytes")
        s = data[pos:pos + n - 1].decode("utf-8", errors="replace")
        pos += n
        return s

    def doubles() -> list[float]:
        nonlocal pos
        n = u32()
        if not n:
            return []
        align(8)
        if pos + 8 * n > len(data):
            raise CdrError("JointState bytes end early")
        v = list(struct.unpack_from(f"<{n}d", data, pos))
        pos += 8 * n
        return v

    try:
        sec, nanosec = _STAMP.unpack_from(data, pos)
    except struct.error as e:
        raise CdrError(f"JointState bytes too short: {e}") from None
    pos += _STAMP.size
    frame = string()
    n_names = u32()
    if n_names > len(data):
        raise CdrError("bad name count in JointState bytes")
    names = [string() for _ in range(n_names)]
    return DecodedJointState(sec * 1_000_000_000 + nanosec, frame, names, doubles(),
                             doubles(), doubles())
