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
    the reader accepts them (see :mod:`saq_sweep.io.encoding`).
"""

from __future__ import annotations

from saq_sweep.io.bags.paths import BagError, BagExistsError, NotABagError, TruncatedBagError, BagTruncatedWarning, deserialize_cdr, jazzy_typestore, partial_path_of, free_bag_name, find_bags, final_path_of
from saq_sweep.io.bags.writer import BagWriter
from saq_sweep.io.bags.reader import BagReader, reindex_bag

__all__ = ["BagError", "BagExistsError", "NotABagError", "TruncatedBagError", "BagTruncatedWarning", "BagWriter", "BagReader", "deserialize_cdr", "jazzy_typestore", "partial_path_of", "free_bag_name", "find_bags", "final_path_of", "reindex_bag"]
