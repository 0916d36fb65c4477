"""Bag errors, the Jazzy typestore, and where bags live: partial and final names, free
names, finding the bags under a folder."""

from __future__ import annotations

import contextlib
import functools
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore
from saq_plant.shared.errors import SaqError

__all__ = ["TRUNCATED_SOURCE_KEY", "BagError", "BagExistsError", "NotABagError", "TruncatedBagError", "BagTruncatedWarning", "deserialize_cdr", "jazzy_typestore", "partial_path_of", "free_bag_name", "find_bags", "final_path_of"]


class BagError(SaqError):
    """Base class of bag errors."""


#: ``metadata.yaml`` ``custom_data`` key of a bag ``saq reindex`` made from a truncated
#: recording (value: the source's name): its reader reports it truncated too, so
#: ``saq report`` gives the reindexed copy the rows and the warning of the original.
TRUNCATED_SOURCE_KEY = "saq_reindexed_from_truncated"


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
    bag writer and reader here (``saq_sweep.thesis.rigbag`` too).  Shared: never register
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
def sigint_deferred() -> Iterator[None]:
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


def inner_bag_name(name: str) -> str:
    return f'{name}_0'


def final_path_of(path: Path) -> Path | None:
    """The bag a :class:`BagWriter` would have finalized from ``path`` -- a
    ``.<name>.partial`` folder or its inner ``<name>_0`` folder -- or None for any other
    path."""
    path = Path(path).absolute()
    for folder in (path, path.parent):
        n = folder.name
        if n.startswith('.') and n.endswith('.partial') and len(n) > len('..partial'):
            if folder is path or path.name == inner_bag_name(n[1:-len('.partial')]):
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
        return is_mcap_file(p)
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


def is_mcap_file(path: Path) -> bool:
    try:
        with path.open('rb') as f:
            return f.read(5) == b'\x89MCAP'
    except OSError:
        return False
