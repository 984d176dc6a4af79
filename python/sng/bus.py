"""Small helpers around the LCM bus shared by the tools and the tests.

The bus itself is always injected (an ``lcm.LCM`` built from a URL): nothing here opens a
default URL behind the caller's back.
"""

from __future__ import annotations

import os
import subprocess
import threading
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Self

import lcm

import sng

#: Base of the multicast URLs the tests use; each test gets its own port (see test_url).
TEST_MULTICAST_GROUP = "239.255.76.67"

#: [bytes] kernel UDP receive buffer every project URL asks for (LCM's recv_buf_size): the
#: node's default too (sng_planner's lcm_recv_buf_bytes). A udpm message arrives as up to
#: 65,487-byte fragments; the kernel drops, silently, whatever does not fit in the socket's
#: buffer before LCM's receive thread reads it. The largest input the node accepts by default
#: is a 4 MiB image (max_image_bytes) or a 1.6 MB route (max_route_points = 100,000); 8 MiB
#: holds either with the rest of a cycle's traffic. The kernel grants at most twice
#: net.core.rmem_max, so 8 MiB needs rmem_max >= 4 MiB (``sysctl -w net.core.rmem_max=4194304``
#: as root; cpp/runtime/README.md "Transport"). LCM warns on stderr when it gets less than it
#: asked for.
RECV_BUF_BYTES = 8 * 1024 * 1024


def with_recv_buf(url: str, recv_buf_bytes: int = RECV_BUF_BYTES) -> str:
    """`url` with ``recv_buf_size`` added when it is a udpm URL that does not set it already."""
    if not url.startswith("udpm://") or "recv_buf_size=" in url or recv_buf_bytes <= 0:
        return url
    return f"{url}{'&' if '?' in url else '?'}recv_buf_size={int(recv_buf_bytes)}"


def test_url(port: int) -> str:
    """A UDP multicast URL on this machine only (ttl=0) on its own port, with the project's
    receive buffer (RECV_BUF_BYTES)."""
    if not 1024 <= port <= 65535:
        raise ValueError(f"port must be in [1024, 65535], got {port}")
    return with_recv_buf(f"udpm://{TEST_MULTICAST_GROUP}:{port}?ttl=0")


def kernel_rmem_max() -> int | None:
    """[bytes] net.core.rmem_max of this machine, None where /proc does not say."""
    try:
        with open("/proc/sys/net/core/rmem_max") as f:
            return int(f.read())
    except (OSError, ValueError):
        return None


def ensure_multicast_route() -> None:
    """Make UDP multicast work between processes on a machine that has only loopback.

    LCM's udpm transport needs a route for 224.0.0.0/4. Machines with a default route have one;
    otherwise (containers with loopback only) this adds ``224.0.0.0/4 dev lo``, which needs root.
    """
    probe = subprocess.run(["ip", "route", "get", "224.0.0.1"], capture_output=True, text=True,
                           check=False)
    if probe.returncode == 0:
        return
    if os.geteuid() != 0:
        raise RuntimeError(
            "no route for multicast 224.0.0.0/4 and not root: run "
            "'sudo ip route add 224.0.0.0/4 dev lo' once"
        )
    subprocess.run(["ip", "route", "add", "224.0.0.0/4", "dev", "lo"], check=True)


def lcm_tool(name: str) -> str:
    """Path of an LCM command-line tool (lcm-logger, lcm-logplayer, lcm-gen, ...) from PyPI lcm.

    The console scripts that pip puts in the venv's bin/ are Python wrappers that run the real
    program as a child; a signal sent to the wrapper does not reach it (lcm-logger then never
    flushes its log). Start the real program instead.
    """
    path = os.path.join(lcm.LCM_BIN_DIR, name)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"LCM tool {name!r} not found in {lcm.LCM_BIN_DIR}")
    return path


def lcm_type_by_fingerprint() -> dict[bytes, type]:
    """Every project LCM type, keyed by the 8-byte fingerprint that starts its messages."""
    return {getattr(sng, name)._get_packed_fingerprint(): getattr(sng, name)
            for name in sng.LCM_TYPES}


def decode(data: bytes):
    """Decode one message of any project type, chosen by its fingerprint (as lcm-spy does)."""
    cls = lcm_type_by_fingerprint().get(data[:8])
    if cls is None:
        raise ValueError(f"message fingerprint {data[:8].hex()} is not a project LCM type")
    return cls.decode(data)


class Collector:
    """Subscribes to channels on a bus handled in a background thread and keeps what arrives.

    >>> with Collector(url, ["TRAJECTORY"]) as c:
    ...     msgs = c.wait("TRAJECTORY", count=3, timeout_s=5.0)
    """

    def __init__(self, url: str, channels: list[str]):
        self.lc = lcm.LCM(url)
        self._lock = threading.Condition()
        self._messages: dict[str, list[tuple[float, bytes]]] = defaultdict(list)
        self._stop = threading.Event()
        for ch in channels:
            self.lc.subscribe(ch, self._on_message)
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _on_message(self, channel: str, data: bytes) -> None:
        with self._lock:
            self._messages[channel].append((time.monotonic(), data))
            self._lock.notify_all()

    def _run(self) -> None:
        while not self._stop.is_set():
            self.lc.handle_timeout(50)

    def __enter__(self) -> Self:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)

    def raw(self, channel: str) -> list[bytes]:
        with self._lock:
            return [d for _, d in self._messages[channel]]

    def wait(
        self,
        channel: str,
        count: int = 1,
        timeout_s: float = 5.0,
        predicate: Callable[[bytes], bool] | None = None,
    ) -> list[bytes]:
        """Block until ``count`` messages (matching ``predicate``) arrived on ``channel``."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while True:
                got = [d for _, d in self._messages[channel] if predicate is None or predicate(d)]
                if len(got) >= count:
                    return got
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(
                        f"{len(got)}/{count} messages on {channel} after {timeout_s} s"
                    )
                self._lock.wait(left)
