"""``BagReader`` (finalized and unfinalized bags, truncation reported) and
``reindex_bag`` (a finalized copy of a bag whose writer was killed)."""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any
import yaml
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Typestore
from saq_sweep.io.bags.paths import TRUNCATED_SOURCE_KEY, BagError, BagExistsError, BagTruncatedWarning, NotABagError, TruncatedBagError, deserialize_cdr, final_path_of, find_bags, is_mcap_file, jazzy_typestore
from saq_sweep.io.bags.writer import BagWriter

__all__ = ["BagReader", "reindex_bag"]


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
        elif not is_mcap_file(p):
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
            if mcaps and all(is_mcap_file(f) for f in mcaps):
                self._fallback(mcaps, f'rosbags could not open it ({err})')
                return
            raise NotABagError(f'{p}: not a readable rosbag2 bag ({err})') from err
        self._reader = reader
        self._typestore = reader.typestore
        self.storage = 'mcap' if all(is_mcap_file(f) for f in mcaps) and mcaps else 'sqlite3'
        for conn in reader.connections:
            c = self._conns.setdefault(conn.topic, _Conn(conn.topic, conn.msgtype))
            c.count += conn.msgcount
        if reader.message_count:
            self._start = reader.start_time
            self._end = reader.end_time - 1  # rosbags reports end as last + 1 ns
        source = (self._bag_info(p).get('custom_data') or {}).get(TRUNCATED_SOURCE_KEY) if p.is_dir() else None
        if source:
            self._mark_truncated(f'saq reindex made it from the truncated recording {source}', 4)

    @staticmethod
    def _bag_info(p: Path) -> dict[str, Any]:
        """``metadata.yaml``'s ``rosbag2_bagfile_information`` of bag folder ``p``; {} when
        it cannot be read."""
        try:
            info = yaml.safe_load((p / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        except (OSError, ValueError, yaml.YAMLError, KeyError, TypeError):  # missing, unreadable, malformed
            return {}
        return info if isinstance(info, dict) else {}

    @classmethod
    def _files_from_metadata(cls, p: Path) -> list[Path]:
        try:
            return [p / f for f in cls._bag_info(p).get('relative_file_paths', [])]
        except TypeError:  # not a list of names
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
        partial = bag.with_name(f'.{bag.name}.partial')
        if final is None and partial.is_dir():
            # ``bag`` is what an earlier reindex made of ``partial``: its destination exists.
            raise BagExistsError(f'{bag} exists (made from {partial.name}, already reindexed); '
                                 f'remove it to reindex again')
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
        marks = {TRUNCATED_SOURCE_KEY: str(bag)} if reader.truncated else {}
        writer = BagWriter(dest, typestore=reader.typestore, staging=dest.with_name(f'.{dest.name}.reindexing'),
                           custom_data=marks)
        try:
            handles = {t: writer.add_topic(t, ty) for t, ty in reader.topics().items()}
            for topic, t, raw, _type in reader.raw_messages():
                writer.write_raw(handles[topic], t, raw)
        except BaseException:
            writer.abort()
            raise
        writer.close()
        return writer.path, writer.message_count, reader.truncated
