"""The sockets processes hold, read from /proc (Linux): how a test shows that nothing
listens or sends beyond 127.0.0.1."""

from __future__ import annotations

import os
import socket
import struct
from pathlib import Path

__all__ = ["process_sockets"]


def _address(hex_addr: str) -> str:
    addr, port = hex_addr.rsplit(":", 1)
    raw = bytes.fromhex(addr)
    if len(raw) == 4:
        host = socket.inet_ntop(socket.AF_INET, struct.pack("<I", int(addr, 16)))
    else:  # /proc prints an IPv6 address as four host-order 32-bit words
        host = socket.inet_ntop(socket.AF_INET6, b"".join(struct.pack("<I", int(addr[k:k + 8], 16))
                                                          for k in range(0, 32, 8)))
    return f"{host}:{int(port, 16)}"


def process_sockets(pids: list[int]) -> list[tuple[str, str, str]]:
    """(protocol, local address, remote address) of every TCP/UDP socket the processes
    ``pids`` hold."""
    inodes: set[str] = set()
    for pid in pids:
        fd_dir = Path(f"/proc/{pid}/fd")
        for fd in fd_dir.iterdir() if fd_dir.exists() else ():
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    out = []
    for proto in ("tcp", "tcp6", "udp", "udp6"):
        path = Path("/proc/net") / proto
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            cols = line.split()
            if cols[9] in inodes:
                out.append((proto, _address(cols[1]), _address(cols[2])))
    return out
