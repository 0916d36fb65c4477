"""rosbag2 (MCAP) bag writing and reading for SAQ, without ROS.

Depends only on ``rosbags`` (>= 0.10, tested with 0.11.9) and ``mcap``; rclpy
is never imported, so offline tools and tests work without a ROS install.

Writing (:class:`BagWriter`)
    Produces a bag directory laid out like Jazzy's ``ros2 bag record -s mcap``::

        <name>/metadata.yaml      # rosbag2 version 9, storage_identifier: mcap
        <name>/<name>_0.mcap

    via ``rosbags.rosbag2.Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)``.
    (rosbags names the MCAP file after its directory, so the writer works in
    ``.<name>.partial/<name>_0/`` and renames that directory to ``<name>`` on
    close: a reader never sees a half-written bag under the final name, and
    ``relative_file_paths`` in metadata.yaml -- and the copy embedded in the
    MCAP -- stay correct.)  ``close()`` runs on normal exit, on exceptions
    and on KeyboardInterrupt (``__exit__``); a second SIGINT arriving while
    closing is deferred until the bag is finalized.  A process killed with
    SIGKILL leaves only ``.<name>.partial/<name>_0/<name>_0.mcap`` without
    summary; :class:`BagReader` can still recover its flushed chunks, and
    :func:`reindex_bag` (``saq reindex``) rewrites them into a finalized bag.
    :meth:`BagWriter.flush` closes the current chunk on demand (the sweep does at
    each segment end).

    MCAP chunks are flushed to disk every ``chunk_size`` bytes (default
    256 KiB, rosbags itself buffers 1 MiB) to bound what a crash loses.

    Compression (``compression``: :data:`BAG_COMPRESSIONS`, default ``zstd``) is the
    MCAP storage's own chunk compression, as rosbag2's MCAP plugin does it
    (``ros2 bag record -s mcap --storage-preset-profile zstd_fast``): every Chunk
    record names its compression (``zstd``, ``lz4`` or ``''``) and any MCAP reader
    decompresses it transparently, a killed recording's complete chunks included.
    rosbag2's own compression layer (``--compression-mode file|message``) is not used,
    so ``metadata.yaml`` says ``compression_format: ''`` and ``compression_mode: ''``
    exactly as a ``ros2 bag record -s mcap`` bag with storage compression does; the
    chunk compression is also named in its ``custom_data``
    (``mcap_chunk_compression``).  zstd runs at level 1 (``bagcompression.ZSTD_LEVEL``),
    lz4 at its frame default.

Reading (:class:`BagReader`)
    Wraps ``rosbags.highlevel.AnyReader`` (rosbag2 MCAP and SQLite3 bags).
    If rosbags cannot open an MCAP bag (file cut mid-way: no footer/summary,
    or metadata.yaml missing), it falls back to ``mcap.stream_reader.
    StreamReader`` which reads records front to back: every message in a
    complete chunk is returned, ``reader.truncated`` is set and one
    :class:`BagTruncatedWarning` is issued (or :class:`TruncatedBagError`
    with ``strict=True``).  Messages serialized by rclpy/Fast-CDR that end
    in an empty float64[] carry up to 8 padding bytes that rosbags rejects;
    the reader accepts them (see :mod:`saq_sweep.encoding`).
"""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import signal
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import yaml
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Typestore

from .bagcompression import (
    BAG_COMPRESSIONS, COMPRESSION_KEY, DEFAULT_BAG_COMPRESSION, ZSTD_LEVEL, check_compression, chunk_compressor)

__all__ = [
    'BagError', 'BagExistsError', 'NotABagError', 'TruncatedBagError',
    'BagTruncatedWarning', 'BagWriter', 'BagReader', 'deserialize_cdr', 'jazzy_typestore',
    'partial_path_of', 'free_bag_name', 'find_bags', 'final_path_of', 'reindex_bag',
    'BAG_COMPRESSIONS', 'DEFAULT_BAG_COMPRESSION', 'ZSTD_LEVEL', 'check_compression', 'chunk_compressor',
]


class BagError(Exception):
    """Base class of bag errors."""


class BagExistsError(BagError, FileExistsError):
    """The target bag path (or its temporary sibling) exists already."""


class NotABagError(BagError):
    """The path is missing, empty or not a rosbag2 bag."""


class TruncatedBagError(BagError):
    """The bag is truncated (only raised by ``BagReader(..., strict=True)``)."""


class BagTruncatedWarning(UserWarning):
    """Issued once when a truncated bag was read as far as possible."""


@functools.lru_cache(maxsize=1)
def jazzy_typestore() -> Typestore:
    """The ROS 2 Jazzy message typestore, built once per process and shared by every
    bag writer and reader here (``saq_sweep.offline.rigbag`` too).  Shared: never register
    further types in it -- a reader that must (a bag's own schemas) builds its own."""
    return get_typestore(Stores.ROS2_JAZZY)


def deserialize_cdr(typestore: Typestore, raw: bytes | memoryview, msgtype: str) -> Any:
    """``typestore.deserialize_cdr`` tolerating Fast-CDR trailing padding.

    rclpy/rmw_fastrtps pad a message ending in an empty 8-byte-aligned
    sequence by 4-8 bytes; rosbags accepts at most 3.  Up to 8 trailing
    bytes are accepted here, anything else still raises ``SerdeError``.
    """
    try:
        return typestore.deserialize_cdr(raw, msgtype)
    except SerdeError as err:
        if 'size mismatch' not in str(err):
            raise
        msgdef = typestore.get_msgdef(msgtype)
        func = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
        message, pos = func(bytes(raw[4:]), 0, msgdef.cls, typestore)
        if len(raw) - 4 - pos > 8:
            raise
        return message


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold back SIGINT (default handler, main thread only) while finalizing."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    pending: list[int] = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if pending:
        raise KeyboardInterrupt


def partial_path_of(bag: Path) -> Path:
    """Where :class:`BagWriter` records ``bag`` until it is finalized: ``.<name>.partial``
    beside it, holding the inner bag folder ``<name>_0`` (see the module docstring)."""
    return bag.with_name(f'.{bag.name}.partial')


def _inner_name(name: str) -> str:
    return f'{name}_0'


def final_path_of(path: Path) -> Path | None:
    """The bag a :class:`BagWriter` would have finalized from ``path`` -- a
    ``.<name>.partial`` folder or its inner ``<name>_0`` folder -- or None for any other
    path."""
    path = Path(path).absolute()
    for folder in (path, path.parent):
        n = folder.name
        if n.startswith('.') and n.endswith('.partial') and len(n) > len('..partial'):
            if folder is path or path.name == _inner_name(n[1:-len('.partial')]):
                return folder.with_name(n[1:-len('.partial')])
    return None


def free_bag_name(folder: Path, base: str) -> str:
    """``base``, or ``base_2``, ``base_3``, ...: the first bag name in ``folder`` that is
    neither a bag nor an unfinalized recording (``saq sweep --resume`` records the
    continuation of an interrupted sweep beside the first bag)."""
    k = 1
    while True:
        name = base if k == 1 else f'{base}_{k}'
        p = Path(folder) / name
        if not (p.exists() or p.is_symlink() or partial_path_of(p).exists()):
            return name
        k += 1


def _is_bag(p: Path) -> bool:
    if p.is_file():
        return _is_mcap_file(p)
    return p.is_dir() and ((p / 'metadata.yaml').exists() or any(p.glob('*.mcap')))


def _part_key(p: Path) -> tuple[str, int]:
    """Sort key of the bags of one output folder: ``bag`` (or ``.bag.partial``) before
    ``bag_2`` before ``bag_10``."""
    name = p.name
    if name.startswith('.') and name.endswith('.partial'):
        name = name[1:-len('.partial')]
    base, _, num = name.rpartition('_')
    if base and num.isdigit():
        return base, int(num)
    return name, 1


def find_bags(path: Path) -> list[Path]:
    """The bags ``path`` names: itself when it is a bag (a bag folder, an MCAP file, or
    the inner folder of an unfinalized recording); for a ``.<name>.partial`` folder its
    inner bag; for an output folder (``saq sweep --out``) every bag in it, finalized or
    not, in recording order (a ``.<name>.partial`` whose ``<name>`` exists -- the bag
    ``saq reindex`` made of it -- is left out).  [] when there is none."""
    p = Path(path)
    if _is_bag(p):
        return [p]
    if not p.is_dir():
        return []
    if final_path_of(p) is not None:  # a .<name>.partial folder
        return [c for c in sorted(p.iterdir()) if c.is_dir() and _is_bag(c)]
    found: list[Path] = []
    for child in sorted(p.iterdir(), key=_part_key):
        if not child.is_dir():
            continue
        final = final_path_of(child)
        if final is not None:
            if not final.exists():  # else the finalized (reindexed) bag is listed itself
                found.extend(c for c in sorted(child.iterdir()) if c.is_dir() and _is_bag(c))
        elif _is_bag(child):
            found.append(child)
    return found


class BagWriter:
    """Write a rosbag2 v9 MCAP bag directory (context manager).

    >>> with BagWriter(tmp / 'run1') as bag:
    ...     h = bag.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
    ...     bag.write(h, t_ns, encoding.make_clock(t_ns))
    ...     bag.write_raw(h, t_ns, rclpy_serialized_bytes)

    The bag is opened in the constructor.  Raises :class:`BagExistsError` if
    ``path`` or its temporary sibling ``.<name>.partial`` exists.
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_size: int = 256 * 1024,
                 typestore: Typestore | None = None, staging: str | os.PathLike[str] | None = None,
                 compression: str = DEFAULT_BAG_COMPRESSION) -> None:
        """``staging``: the temporary folder to record in (default ``.<name>.partial``
        beside ``path``; ``reindex_bag`` uses another, the partial one being its source).
        ``compression``: the MCAP chunk compression (:data:`BAG_COMPRESSIONS`; ValueError
        naming ``compression`` for any other, before anything is created)."""
        compressor = chunk_compressor(compression)
        self.compression = compression
        self.path = Path(path).absolute()
        name = self.path.name
        if not name or name in {'.', '..'}:
            raise BagError(f'invalid bag path {str(path)!r}')
        self.chunk_size = int(chunk_size)
        self.typestore = typestore if typestore is not None else jazzy_typestore()
        self.partial_path = partial_path_of(self.path) if staging is None else Path(staging).absolute()
        self.mcap_name = f'{name}_0.mcap'
        if self.path.exists() or self.path.is_symlink():
            raise BagExistsError(f'{self.path} exists already, not overwriting')
        if self.partial_path.exists():
            raise BagExistsError(
                f'{self.partial_path} exists (leftover of an interrupted or concurrent '
                f'recording of {self.path}); remove it or choose another name')
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.partial_path.mkdir()
        except FileExistsError:
            raise BagExistsError(f'{self.partial_path} exists already') from None
        self._inner = self.partial_path / _inner_name(name)
        self._writer: Writer | None = Writer(
            self._inner, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            self._writer.set_custom_data(COMPRESSION_KEY, compression)
            self._writer.open()
            if compressor is not None:
                _set_chunk_compression(self._writer.storage, compression, compressor)
        except BaseException:
            shutil.rmtree(self.partial_path, ignore_errors=True)
            raise
        self._topics: dict[str, Any] = {}
        self.message_count = 0
        self.closed = False

    # -- topics and messages ----------------------------------------------
    def add_topic(self, name: str, msgtype: str) -> Any:
        """Register ``name`` with ``msgtype`` (e.g. 'sensor_msgs/msg/Imu'); returns a handle."""
        writer = self._require_open()
        if name in self._topics:
            raise BagError(f'topic {name!r} already added')
        if msgtype not in self.typestore.types:
            raise BagError(f'unknown message type {msgtype!r} for topic {name!r}')
        try:
            handle = writer.add_connection(name, msgtype, typestore=self.typestore)
        except WriterError as err:
            raise BagError(str(err)) from err
        self._topics[name] = handle
        return handle

    def write(self, handle: Any, timestamp_ns: int, message: Any) -> None:
        """Serialize a rosbags message object with the typestore and write it."""
        self.write_raw(handle, timestamp_ns,
                       self.typestore.serialize_cdr(message, handle.msgtype))

    def write_raw(self, handle: Any, timestamp_ns: int, data: bytes | bytearray | memoryview) -> None:
        """Write CDR bytes as they are (e.g. rclpy ``serialize_message`` output)."""
        writer = self._require_open()
        timestamp_ns = int(timestamp_ns)
        if timestamp_ns < 0:
            raise ValueError(f'timestamp_ns must be >= 0, got {timestamp_ns}')
        if handle not in writer.connections:
            raise BagError(f'unknown topic handle {handle!r}')
        writer.write(handle, timestamp_ns, bytes(data))
        self.message_count += 1
        storage = writer.storage
        chunk = getattr(storage, 'chunk', None)
        if chunk is not None and chunk.bio.tell() >= self.chunk_size:
            self.flush()

    def flush(self) -> None:
        """Close the current MCAP chunk and hand it to the OS: every message written so
        far survives a kill of this process (the sweep calls it at each segment end, so
        a killed recording holds every segment whose CSV row was written)."""
        storage = self._require_open().storage
        chunk = getattr(storage, 'chunk', None)
        if chunk is not None and chunk.bio.tell() > 0:
            storage.close_chunk()  # rosbags McapWriter internals, guarded above
        bio = getattr(storage, 'bio', None)
        if bio is not None:
            bio.flush()

    # -- finalization --------------------------------------------------------
    def close(self) -> None:
        """Finalize (summary, metadata.yaml) and move into place. Idempotent."""
        if self.closed:
            return
        with _sigint_deferred():
            writer, self._writer = self._writer, None
            if writer is not None:
                writer.close()
            if self.path.exists() or self.path.is_symlink():
                self.closed = True
                raise BagExistsError(
                    f'{self.path} appeared while recording; finalized bag left in '
                    f'{self._inner}')
            os.rename(self._inner, self.path)
            with contextlib.suppress(OSError):
                self.partial_path.rmdir()
            self.closed = True

    def abort(self) -> None:
        """Give the recording up: nothing is finalized, the temporary folder is removed
        (a bag that would be incomplete never appears under its name)."""
        if self.closed:
            return
        writer, self._writer = self._writer, None
        self.closed = True
        if writer is not None:
            with contextlib.suppress(WriterError, OSError):
                writer.close()
        shutil.rmtree(self.partial_path, ignore_errors=True)

    def _require_open(self) -> Writer:
        if self._writer is None:
            raise BagError(f'bag {self.path} is closed')
        return self._writer

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        self.close()
        return False


def _set_chunk_compression(storage: Any, name: str, compressor: Callable[[bytes], bytes]) -> None:
    """Make rosbags' MCAP storage writer compress its chunks with ``compressor``.

    rosbags' public ``Writer.set_compression(CompressionMode.STORAGE, ...)`` offers zstd
    at its default level only; the storage writer keeps the chunk compression's name
    and function in two attributes (rosbags 0.10-0.11), set here -- guarded, so that a
    rosbags without them fails loudly instead of writing uncompressed chunks."""
    if not (isinstance(getattr(storage, 'compression', None), str) and callable(getattr(storage, 'compressor', None))):
        raise BagError(f'this rosbags ({type(storage).__module__}) does not expose MCAP chunk compression; '
                       'record with compression none')
    storage.compression = name
    storage.compressor = compressor


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------

class _Conn:
    __slots__ = ('topic', 'msgtype', 'count')

    def __init__(self, topic: str, msgtype: str) -> None:
        self.topic, self.msgtype, self.count = topic, msgtype, 0


class BagReader:
    """Read a rosbag2 bag (MCAP or SQLite3) as decoded rosbags messages.

    Attributes: ``path``, ``truncated`` (bool), ``storage`` ('mcap',
    'sqlite3', or 'mcap-stream' for the truncation fallback).
    """

    def __init__(self, path: str | os.PathLike[str], *, strict: bool = False) -> None:
        self.path = Path(path)
        self.strict = strict
        self.truncated = False
        self.storage = ''
        self._reader: Any = None
        self._typestore: Typestore = jazzy_typestore()
        self._files: list[Path] = []
        self._conns: dict[str, _Conn] = {}
        self._start: int | None = None
        self._end: int | None = None
        self._warned = False
        self._closed = False
        self._open()

    # -- opening --------------------------------------------------------------
    def _open(self) -> None:
        p = self.path
        if not p.exists():
            raise NotABagError(f'{p}: no such file or directory, not a bag')
        if p.is_dir():
            meta = p / 'metadata.yaml'
            mcaps = sorted(p.glob('*.mcap'))
            if not meta.exists():
                if not mcaps:
                    what = 'empty directory' if not any(p.iterdir()) else 'no metadata.yaml'
                    raise NotABagError(f'{p}: not a rosbag2 bag ({what})')
                self._fallback(mcaps, 'metadata.yaml missing (recording not finalized)')
                return
        elif not _is_mcap_file(p):
            raise NotABagError(f'{p}: not a rosbag2 bag (a file that is neither a bag '
                               'directory nor an MCAP file)')
        else:
            mcaps = [p]
        try:
            from rosbags.highlevel import AnyReader
            reader = AnyReader([p])
            reader.open()
        except Exception as err:  # rosbags raises several unrelated types
            mcaps = self._files_from_metadata(p) or mcaps
            if mcaps and all(_is_mcap_file(f) for f in mcaps):
                self._fallback(mcaps, f'rosbags could not open it ({err})')
                return
            raise NotABagError(f'{p}: not a readable rosbag2 bag ({err})') from err
        self._reader = reader
        self._typestore = reader.typestore
        self.storage = 'mcap' if all(_is_mcap_file(f) for f in mcaps) and mcaps else 'sqlite3'
        for conn in reader.connections:
            c = self._conns.setdefault(conn.topic, _Conn(conn.topic, conn.msgtype))
            c.count += conn.msgcount
        if reader.message_count:
            self._start = reader.start_time
            self._end = reader.end_time - 1  # rosbags reports end as last + 1 ns

    @staticmethod
    def _files_from_metadata(p: Path) -> list[Path]:
        try:
            info = yaml.safe_load((p / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
            return [p / f for f in info['relative_file_paths']]
        except Exception:
            return []

    def _fallback(self, files: list[Path], reason: str) -> None:
        files = [f for f in files if f.exists()]
        if not files:
            raise NotABagError(f'{self.path}: not a bag ({reason}; no MCAP data)')
        self._files = files
        self.storage = 'mcap-stream'
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        complete = True
        for _topic, t, _raw, _type, ok in self._stream(decode=False):
            if not ok:
                complete = False
                break
            self._start = t if self._start is None else min(self._start, t)
            self._end = t if self._end is None else max(self._end, t)
        self._mark_truncated(reason if complete else f'{reason}; data cut mid-file', 5)

    def _mark_truncated(self, reason: str, stacklevel: int = 3) -> None:
        self.truncated = True
        msg = (f'{self.path}: truncated or unfinalized bag ({reason}); read '
               f'{self.count()} complete messages')
        if self.strict:
            raise TruncatedBagError(msg)
        if not self._warned:
            self._warned = True
            warnings.warn(msg, BagTruncatedWarning, stacklevel=stacklevel)

    def _stream(self, decode: bool) -> Iterator[tuple[str, int, bytes, str, bool]]:
        """Yield (topic, log_time, raw, msgtype, True); a final ok=False on damage."""
        from mcap.records import Channel, Message, Schema
        from mcap.stream_reader import StreamReader

        counting = not decode
        for file in self._files:
            schemas: dict[int, Any] = {}
            channels: dict[int, tuple[str, str]] = {}
            with file.open('rb') as f:
                records = StreamReader(f, skip_magic=False, validate_crcs=False).records
                while True:
                    try:
                        rec = next(records)
                    except StopIteration:
                        break
                    except Exception:  # mcap EndOfFile/McapError, struct errors
                        yield ('', 0, b'', '', False)
                        return
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec
                        self._register_schema(rec)
                    elif isinstance(rec, Channel):
                        schema = schemas.get(rec.schema_id)
                        msgtype = schema.name if schema is not None else ''
                        channels[rec.id] = (rec.topic, msgtype)
                        if counting:
                            self._conns.setdefault(rec.topic, _Conn(rec.topic, msgtype))
                    elif isinstance(rec, Message):
                        topic, msgtype = channels.get(rec.channel_id, ('', ''))
                        if not topic:
                            continue
                        if counting:
                            self._conns[topic].count += 1
                        yield (topic, rec.log_time, rec.data, msgtype, True)

    def _register_schema(self, schema: Any) -> None:
        if schema.name in self._typestore.types or schema.encoding != 'ros2msg':
            return
        with contextlib.suppress(Exception):
            self._typestore.register(get_types_from_msg(
                schema.data.decode() if isinstance(schema.data, bytes) else schema.data,
                schema.name))

    # -- queries ------------------------------------------------------------------
    @property
    def typestore(self) -> Typestore:
        """The message types this reader decodes with (the bag's own schemas included)."""
        return self._typestore

    def topics(self) -> dict[str, str]:
        """Topic name -> message type."""
        return {name: c.msgtype for name, c in sorted(self._conns.items())}

    def count(self, topic: str | None = None) -> int:
        """Messages on ``topic`` (0 if absent), or in total when ``topic`` is None."""
        if topic is None:
            return sum(c.count for c in self._conns.values())
        c = self._conns.get(topic)
        return c.count if c is not None else 0

    @property
    def start_ns(self) -> int | None:
        """Log time of the first message (None for an empty bag)."""
        return self._start

    @property
    def end_ns(self) -> int | None:
        """Log time of the last message (None for an empty bag)."""
        return self._end

    @property
    def duration_ns(self) -> int:
        """Last minus first message log time (0 for fewer than two messages)."""
        if self._start is None or self._end is None:
            return 0
        return self._end - self._start

    def messages(self, topics: Iterable[str] | str | None = None) -> Iterator[tuple[str, int, Any]]:
        """Yield (topic, log_time_ns, decoded message).

        Ordered by log time for intact bags (rosbags merges), in file order in
        the truncation fallback.  Stops quietly (``truncated`` + one warning)
        at damaged data instead of raising.
        """
        for topic, t, raw, msgtype in self.raw_messages(topics):
            yield topic, t, self._decode(raw, msgtype, topic)

    def raw_messages(self, topics: Iterable[str] | str | None = None) -> Iterator[tuple[str, int, bytes, str]]:
        """Yield (topic, log_time_ns, CDR bytes, message type) -- as ``messages``, undecoded."""
        if isinstance(topics, str):
            topics = [topics]
        wanted = None if topics is None else set(topics)
        if self._closed:
            raise BagError(f'bag {self.path} is closed')
        if self.storage == 'mcap-stream':
            for topic, t, raw, msgtype, ok in self._stream(decode=True):
                if not ok:
                    break
                if wanted is None or topic in wanted:
                    yield topic, t, bytes(raw), msgtype
            return
        reader = self._reader
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if wanted is not None and not conns:
            return
        raw_iter = reader.messages(connections=conns)
        while True:
            try:
                conn, t, raw = next(raw_iter)
            except StopIteration:
                return
            except Exception as err:
                self._mark_truncated(f'read error: {err}')
                return
            yield conn.topic, t, bytes(raw), conn.msgtype

    def _decode(self, raw: bytes, msgtype: str, topic: str) -> Any:
        try:
            return deserialize_cdr(self._typestore, raw, msgtype)
        except Exception as err:
            raise BagError(f'{self.path}: cannot decode {msgtype} on {topic}: {err}') from err

    # -- lifetime ----------------------------------------------------------------
    def close(self) -> None:
        """Release the underlying reader. Idempotent."""
        self._closed = True
        reader, self._reader = self._reader, None
        if reader is not None:
            reader.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        self.close()
        return False


def _is_mcap_file(path: Path) -> bool:
    try:
        with path.open('rb') as f:
            return f.read(5) == b'\x89MCAP'
    except OSError:
        return False


def reindex_bag(src: str | os.PathLike[str], dest: str | os.PathLike[str] | None = None) -> tuple[Path, int, bool]:
    """Make a finalized rosbag2 bag (``metadata.yaml`` and an MCAP with summary) of the
    readable messages of ``src``, as ``ros2 bag reindex`` does for a recording whose
    writer was killed: every message of every complete chunk is rewritten, with its log
    time and CDR bytes, by rosbags' writer (:class:`BagWriter`) into the new bag
    ``dest`` -- by default the bag the writer would have finalized (``OUT/bag`` for
    ``OUT/.bag.partial``), else ``<src>_reindexed``.  ``src`` is left as it is and
    ``dest`` must not exist (:class:`BagExistsError`).  Returns (dest, messages, whether
    ``src`` was truncated)."""
    bags = find_bags(Path(src))
    if not bags:
        raise NotABagError(f'{src}: not a rosbag2 bag, nor a folder holding one')
    if len(bags) > 1:
        names = ', '.join(str(b) for b in bags)
        raise NotABagError(f'{src}: holds {len(bags)} bags ({names}); name one')
    bag = bags[0]
    if dest is None:
        final = final_path_of(bag)
        dest = final if final is not None else bag.with_name(f'{bag.name.removesuffix(".mcap")}_reindexed')
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', BagTruncatedWarning)
        reader = BagReader(bag)
    with reader:
        if not reader.topics():
            raise NotABagError(f'{bag}: nothing readable in it (no topic, no message)')
        for topic, msgtype in reader.topics().items():
            if msgtype not in reader.typestore.types:
                raise BagError(f'{bag}: topic {topic} has no usable schema ({msgtype or "none"})')
        dest = Path(dest)
        writer = BagWriter(dest, typestore=reader.typestore, staging=dest.with_name(f'.{dest.name}.reindexing'))
        try:
            handles = {t: writer.add_topic(t, ty) for t, ty in reader.topics().items()}
            for topic, t, raw, _type in reader.raw_messages():
                writer.write_raw(handles[topic], t, raw)
        except BaseException:
            writer.abort()
            raise
        writer.close()
        return writer.path, writer.message_count, reader.truncated
