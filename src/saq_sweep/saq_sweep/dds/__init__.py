"""SAQ's Fast DDS profiles (one home: every SAQ process, script and test picks its
profile here).

``shm_loopback.xml`` (the default): Fast DDS shared memory for data between processes
on this host and UDPv4 bound to 127.0.0.1 only for discovery; ``loopback.xml``: UDPv4
on 127.0.0.1 only, for data too.  Neither has a builtin transport, so no process ever
sends to a non-loopback address; shared memory never leaves the host.
The repository's ``config/dds/`` holds the same files (a test checks they are equal).
"""
from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

#: the profile each choice names (``SAQ_DDS=shm|udp`` in ``scripts/ros_env.sh``)
PROFILES: dict[str, str] = {"shm": "shm_loopback.xml", "udp": "loopback.xml"}
#: the default choice
DEFAULT_DDS = "shm"


def profile_path(choice: str = DEFAULT_DDS) -> Path:
    """The shipped profile file of ``choice`` (a key of :data:`PROFILES`)."""
    if choice not in PROFILES:
        raise ValueError(f"dds: {choice!r} is not one of {', '.join(PROFILES)}")
    return Path(str(resources.files(__name__) / PROFILES[choice]))


def ensure_loopback_dds(environ: dict[str, str] | None = None) -> None:
    """Point Fast DDS at SAQ's default profile unless the caller chose one
    (``FASTRTPS_DEFAULT_PROFILES_FILE`` already set); call before the first DDS
    participant exists.  The in-process graph needs no network; keeping discovery on
    127.0.0.1 by default makes ``saq sweep --engine graph``, ``saq demo`` and
    ``saq figures`` safe on any host."""
    env = os.environ if environ is None else environ
    if not env.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile_path())
