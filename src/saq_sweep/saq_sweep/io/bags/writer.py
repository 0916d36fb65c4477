"""``BagWriter``: a rosbag2 (MCAP) bag written under a partial name and renamed when
finalized, with chunk compression and SIGINT deferred while it closes."""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys.store import Typestore
from saq_sweep.io.compression import COMPRESSION_KEY, DEFAULT_BAG_COMPRESSION, chunk_compressor
from saq_sweep.io.bags.paths import BagError, BagExistsError, inner_bag_name, jazzy_typestore, partial_path_of, sigint_deferred

__all__ = ["BagWriter"]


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
                 compression: str = DEFAULT_BAG_COMPRESSION, custom_data: Mapping[str, str] | None = None) -> None:
        """``staging``: the temporary folder to record in (default ``.<name>.partial``
        beside ``path``; ``reindex_bag`` uses another, the partial one being its source).
        ``custom_data``: more ``metadata.yaml`` ``custom_data`` entries (strings).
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
        self._inner = self.partial_path / inner_bag_name(name)
        self._writer: Writer | None = Writer(
            self._inner, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            self._writer.set_custom_data(COMPRESSION_KEY, compression)
            for key, value in (custom_data or {}).items():
                self._writer.set_custom_data(key, value)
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
        with sigint_deferred():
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
