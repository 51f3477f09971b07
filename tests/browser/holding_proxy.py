"""A loopback TCP proxy between the page and the server that a test uses to see a stream
mid-way whatever the machine's speed: armed with ``hold_sessions_after(n)``, it passes the
first ``n`` bytes of each ``POST /v1/sessions`` reply to the page and keeps the rest until
``release()``. It goes on reading from the server meanwhile, so the server never sees a
stalled reader (its write timeout plays no part); only the page waits.
"""

from __future__ import annotations

import select
import socket
import threading

CHUNK = 1 << 16
# How often a held connection looks at whether it has been released.
RECHECK_S = 0.02


class HoldingProxy:
    def __init__(self, upstream: tuple[str, int]):
        self.upstream = upstream
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.url = f"http://127.0.0.1:{self.listener.getsockname()[1]}"
        self.limit: int | None = None
        self.released = threading.Event()
        # Set once a session reply has reached its limit and bytes are being kept back.
        self.holding = threading.Event()
        self._closed = False
        threading.Thread(target=self._accept, daemon=True).start()

    def hold_sessions_after(self, n_bytes: int):
        self.limit = n_bytes
        self.released.clear()
        self.holding.clear()

    def release(self):
        self.released.set()

    def close(self):
        self._closed = True
        self.released.set()
        self.listener.close()

    def _accept(self):
        while not self._closed:
            try:
                down, _ = self.listener.accept()
            except OSError:
                return
            try:
                up = socket.create_connection(self.upstream)
            except OSError:
                down.close()
                continue
            conn = {"session": False, "sent": 0}
            threading.Thread(target=self._upstream, args=(down, up, conn), daemon=True).start()
            threading.Thread(target=self._downstream, args=(up, down, conn), daemon=True).start()

    def _upstream(self, down: socket.socket, up: socket.socket, conn: dict):
        """The page's requests, passed on as they come; notes a session request."""
        try:
            while data := down.recv(CHUNK):
                if b"POST /v1/sessions " in data:
                    conn["session"], conn["sent"] = True, 0
                up.sendall(data)
        except OSError:
            pass
        finally:
            _shutdown(up)

    def _holds(self, conn: dict) -> bool:
        return conn["session"] and self.limit is not None and not self.released.is_set()

    def _downstream(self, up: socket.socket, down: socket.socket, conn: dict):
        """The server's replies, passed on up to the limit while held, the rest kept."""
        kept: list[bytes] = []
        try:
            while True:
                readable, _, _ = select.select([up], [], [], RECHECK_S)
                if kept and not self._holds(conn):
                    down.sendall(b"".join(kept))
                    kept.clear()
                if not readable:
                    continue
                data = up.recv(CHUNK)
                if not data:
                    break
                if self._holds(conn):
                    room = max(self.limit - conn["sent"], 0) if not kept else 0
                    if room:
                        down.sendall(data[:room])
                        conn["sent"] += min(room, len(data))
                    if len(data) > room:
                        kept.append(data[room:])
                        self.holding.set()
                    continue
                down.sendall(data)
                conn["sent"] += len(data)
            if kept:
                self.released.wait()
                down.sendall(b"".join(kept))
        except OSError:
            pass
        finally:
            _shutdown(down)


def _shutdown(s: socket.socket):
    try:
        s.shutdown(socket.SHUT_WR)
    except OSError:
        pass
