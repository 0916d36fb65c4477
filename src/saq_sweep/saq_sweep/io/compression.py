"""MCAP chunk compression of SAQ's bags: the names, the default, the compressors.

Standard library only at module level: the ``saq`` command line builds its
``--bag-compression`` choices from here without importing rosbags.  The compressors
import ``zstandard`` and ``lz4`` (both dependencies of ``mcap``) when asked for.
Where the compression is recorded and why: ``saq_sweep.io.bags``'s module docstring.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["BAG_COMPRESSIONS", "DEFAULT_BAG_COMPRESSION", "ZSTD_LEVEL", "COMPRESSION_KEY", "check_compression",
           "chunk_compressor"]

#: MCAP chunk compressions a bag can be written with (``--bag-compression``, the sweep
#: node's ``bag_compression`` parameter); the first is the default.
BAG_COMPRESSIONS: tuple[str, ...] = ("zstd", "lz4", "none")
DEFAULT_BAG_COMPRESSION = BAG_COMPRESSIONS[0]
#: zstd level of the chunks: a fast level, as rosbag2's ``zstd_fast`` preset.  On a
#: graph recording's chunks level 1 compresses to 13.3 % against level 3's 13.1 %, at
#: about half the CPU time (326 against 173 MB/s, this machine).
ZSTD_LEVEL = 1
#: ``metadata.yaml`` ``custom_data`` key naming the chunk compression.
COMPRESSION_KEY = "mcap_chunk_compression"


def check_compression(name: str, parameter: str = "compression") -> str:
    """``name`` if it is one of :data:`BAG_COMPRESSIONS`, else ValueError naming ``parameter``."""
    if name not in BAG_COMPRESSIONS:
        raise ValueError(f"{parameter}: must be one of {', '.join(BAG_COMPRESSIONS)} (got {name!r})")
    return name


def chunk_compressor(name: str) -> Callable[[bytes], bytes] | None:
    """The function compressing one MCAP chunk for ``name`` (None for ``none``)."""
    check_compression(name)
    if name == "zstd":
        import zstandard

        return zstandard.ZstdCompressor(level=ZSTD_LEVEL).compress
    if name == "lz4":
        import lz4.frame

        return lz4.frame.compress
    return None
