"""Serialized (CDR) lockstep messages without the per-message Python object conversion.

The lockstep exchange runs one message each way per control period (1 kHz), so the
cost of rclpy's conversion between Python message objects and CDR bytes matters:
about 6-10 us per message against 1-2 us for the code here (measured on the 2-core CI
machine; see ``benchmarks/bench_graph.py``).

* Readers: the few numbers a lockstep callback needs, read straight from the bytes of a
  ``raw=True`` subscription (XCDR1 little endian, what rmw_fastrtps sends).  Anything
  else falls back to ``rclpy.serialization.deserialize_message``.
* :class:`FixedLayout`: for a message whose strings and array lengths never change
  (the measurement ``JointState`` with its fixed channel names, the command
  ``Float64MultiArray`` of fixed length), rclpy serializes a prototype once; the byte
  offsets of the numeric fields are located with sentinel values, and each message is
  then the template with the numbers packed in.  It has the length and layout of
  ``serialize_message``'s output and decodes to the same message (checked at
  construction and in ``tests/test_cdr.py``; alignment padding is unspecified in CDR,
  and Fast CDR leaves it uninitialised, so the bytes themselves can differ there).
  It is published with ``Publisher.publish(bytes)``.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any
from saq_plant.shared.errors import SaqError

_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_CDR_LE = b"\x00\x01"  # encapsulation header of little-endian plain CDR


def _align(off: int, n: int) -> int:
    # CDR alignment is relative to the body, which starts after the 4-byte encapsulation
    return off + (-(off - 4)) % n


def _skip_string(raw: bytes, off: int) -> int:
    off = _align(off, 4)
    (n,) = _U32.unpack_from(raw, off)
    return off + 4 + n


def read_float64_array(raw: bytes) -> tuple[float, ...]:
    """``data`` of a serialized std_msgs/Float64MultiArray."""
    if raw[:2] != _CDR_LE:
        from rclpy.serialization import deserialize_message
        from std_msgs.msg import Float64MultiArray

        return tuple(deserialize_message(raw, Float64MultiArray).data)
    (ndim,) = _U32.unpack_from(raw, 4)
    off = 8
    for _ in range(ndim):
        off = _skip_string(raw, off)  # label
        off = _align(off, 4) + 8  # size, stride
    off = _align(off, 4) + 4  # data_offset
    (n,) = _U32.unpack_from(raw, off)
    off = _align(off + 4, 8)
    return struct.unpack_from(f"<{n}d", raw, off)


def read_joint_state_position(raw: bytes) -> tuple[int, tuple[float, ...]]:
    """(stamp ns, ``position``) of a serialized sensor_msgs/JointState."""
    stamp, position, _, _ = read_joint_state(raw, arrays=1)
    return stamp, position


def read_joint_state(raw: bytes, arrays: int = 3) -> tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """(stamp ns, ``position``, ``velocity``, ``effort``) of a serialized
    sensor_msgs/JointState (only the first ``arrays`` of the three are read; the rest
    are empty)."""
    if raw[:2] != _CDR_LE:
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import JointState

        m = deserialize_message(raw, JointState)
        full = (tuple(m.position), tuple(m.velocity), tuple(m.effort))
        return (m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec,
                *(full[i] if i < arrays else () for i in range(3)))  # type: ignore[return-value]
    sec, nsec = _STAMP.unpack_from(raw, 4)
    off = _skip_string(raw, 12)  # frame_id
    off = _align(off, 4)
    (nn,) = _U32.unpack_from(raw, off)
    off += 4
    for _ in range(nn):
        off = _skip_string(raw, off)
    out: list[tuple[float, ...]] = []
    for _ in range(arrays):
        off = _align(off, 4)
        (n,) = _U32.unpack_from(raw, off)
        off = _align(off + 4, 8)
        out.append(struct.unpack_from(f"<{n}d", raw, off))
        off += 8 * n
    out += [()] * (3 - arrays)
    return sec * 1_000_000_000 + nsec, out[0], out[1], out[2]


def _resolve(msg: Any, path: str) -> tuple[Any, str]:
    *parents, leaf = path.split(".")
    for name in parents:
        msg = getattr(msg, name)
    return msg, leaf


class LayoutError(SaqError):
    """The prototype cannot be packed by offset (a field not found once, or not fixed)."""


class FixedLayout:
    """Serialize messages of one fixed layout by packing numbers into a template.

    ``fields`` are attribute paths of the prototype, e.g. ``("header.stamp",
    "position")`` for a JointState or ``("linear_acceleration.z",)``.  The kind of each
    field is taken from the prototype: a ``builtin_interfaces/Time`` is packed from
    integer nanoseconds, a float from a float, a float64 array from a sequence of its
    prototype length (which is then fixed).  Everything else keeps the prototype's
    values.  :meth:`pack` takes one value per field, in order, and returns CDR bytes.
    """

    def __init__(self, prototype: Any, fields: Sequence[str]) -> None:
        from rclpy.serialization import deserialize_message, serialize_message

        self._type = type(prototype)
        self._fields = tuple(fields)
        kinds: list[tuple[str, int]] = []
        for path in self._fields:
            owner, leaf = _resolve(prototype, path)
            value = getattr(owner, leaf)
            if hasattr(value, "sec") and hasattr(value, "nanosec"):
                kinds.append(("stamp", 1))
            elif isinstance(value, float):
                kinds.append(("f64", 1))
            else:
                n = len(value)
                if n == 0:
                    raise LayoutError(f"{path}: an empty array has no offset to pack into")
                setattr(owner, leaf, [float(v) for v in value])
                kinds.append(("f64", n))
        self._kinds = tuple(kinds)
        base = serialize_message(prototype)
        if base[:2] != _CDR_LE:
            raise LayoutError(f"{self._type.__name__}: not little-endian CDR")
        offsets: list[int] = []
        for i, (path, (kind, n)) in enumerate(zip(self._fields, self._kinds)):
            owner, leaf = _resolve(prototype, path)
            saved = getattr(owner, leaf)
            if kind == "stamp":
                sentinel = _STAMP.pack(0x5A3C7E00 + i, 0x3B9A0000 + i)  # nanosec < 1e9
                saved_t = (saved.sec, saved.nanosec)
                saved.sec, saved.nanosec = _STAMP.unpack(sentinel)
            else:
                values = [(-1.0) ** j * 1.2345678901234567e-250 * (1 + 1e-9 * (64 * i + j)) for j in range(n)]
                sentinel = struct.pack(f"<{n}d", *values)
                setattr(owner, leaf, values if n > 1 or not isinstance(saved, float) else values[0])
            raw = serialize_message(prototype)
            if kind == "stamp":
                saved.sec, saved.nanosec = saved_t
            else:
                setattr(owner, leaf, saved)
            at = raw.find(sentinel)
            if at < 0 or raw.find(sentinel, at + 1) >= 0 or len(raw) != len(base):
                raise LayoutError(f"{self._type.__name__}.{path}: not at one fixed offset")
            offsets.append(at)
        self._template = base
        self._packers = tuple(
            (off, _STAMP if kind == "stamp" else struct.Struct(f"<{n}d"), kind, n)
            for off, (kind, n) in zip(offsets, self._kinds))
        if deserialize_message(self._template, self._type) != prototype:
            raise LayoutError(f"{self._type.__name__}: template does not round-trip")

    @property
    def fields(self) -> tuple[str, ...]:
        return self._fields

    def pack(self, *values: Any) -> bytes:
        """CDR bytes of the prototype with ``values`` (one per field) filled in."""
        if len(values) != len(self._packers):
            raise TypeError(f"pack() takes {len(self._packers)} values ({', '.join(self._fields)}), got {len(values)}")
        buf = bytearray(self._template)
        for i, (off, packer, kind, n) in enumerate(self._packers):
            value = values[i]
            if kind == "stamp":
                packer.pack_into(buf, off, *divmod(int(value), 1_000_000_000))
            elif n == 1 and not isinstance(value, (list, tuple)):
                packer.pack_into(buf, off, value)
            elif len(value) != n:
                raise ValueError(f"{self._fields[i]}: {n} values expected, got {len(value)}")
            else:
                packer.pack_into(buf, off, *value)
        return bytes(buf)
