"""`funnels run FILE --serve 127.0.0.1:PORT`: the replay page, live, while the run goes on.

The executor hands every log record to a `LiveRun` as it writes it. A small HTTP server on the loopback
interface serves `/`, the page `funnels view` writes (in live mode, without frames); `/data.json`, the page's
data for the run so far; and `/events`, server-sent events: `tick` each time ticks were added, `end` when the
run has ended. The page fetches the data again on each event and follows the newest tick unless the user has
moved the slider back. Loopback only: the page shows a lab's run to the person running it, nobody else.
"""

from __future__ import annotations

import json
import socket
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from funnels.replay import finite, replay_data, replay_page, summary_html
from funnels.tree.status import LOG_FORMAT, RunLog

LOOPBACK = ("127.0.0.1", "::1", "localhost")
LINGER_S = 3.0  # after the run's end, so that every page gets its last data


class ServeAddressError(ValueError):
    """`--serve` names no loopback HOST:PORT."""


def parse_address(text: str) -> tuple[str, int]:
    """HOST:PORT on the loopback interface ([::1]:PORT for IPv6); ServeAddressError otherwise."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ServeAddressError(f"--serve {text}: give HOST:PORT, e.g. 127.0.0.1:8765")
    if host not in LOOPBACK:
        raise ServeAddressError(f"--serve {text}: the live page is served on the loopback interface only "
                                f"({', '.join(LOOPBACK)})")
    return host, int(port)


class LiveRun:
    """The run's log records so far, shared between the executor (which adds) and the server's threads."""

    def __init__(self) -> None:
        self._records: list[dict[str, Any]] = []
        self._changed = threading.Condition()

    def add(self, record: dict[str, Any]) -> None:
        with self._changed:
            self._records.append(record)
            self._changed.notify_all()

    def log(self) -> RunLog:
        """The run so far as a log read back (the last tree record: a demonstration may precede the tree's)."""
        with self._changed:
            records = list(self._records)
        trees = [r for r in records if r["record"] == "tree"]
        tree = trees[-1] if trees else {"record": "tree", "format": LOG_FORMAT, "nodes": []}
        ticks = [r for r in records if r["record"] == "tick"]
        end = next((r for r in records if r["record"] == "end"), None)
        return RunLog(tree["nodes"], ticks, end, tree, tree.get("format", LOG_FORMAT), 1, len(records))

    def wait(self, seen: int, timeout_s: float) -> int:
        """Blocks until more than `seen` records exist (or the timeout); returns how many there are."""
        with self._changed:
            self._changed.wait_for(lambda: len(self._records) > seen, timeout=timeout_s)
            return len(self._records)

    @property
    def ended(self) -> bool:
        with self._changed:
            return any(r["record"] == "end" for r in self._records)


class _Server(ThreadingHTTPServer):
    def handle_error(self, request: Any, client_address: Any) -> None:
        """A page closed or reloaded mid-answer is no error; anything else is reported as usual."""
        if not isinstance(sys.exc_info()[1], ConnectionError):
            super().handle_error(request, client_address)


class LiveServer:
    """The HTTP server of one run, in a thread of its own."""

    def __init__(self, live: LiveRun, host: str, port: int):
        self.live = live
        handler = type("Handler", (_Handler,), {"live": live})
        server = type("Server", (_Server,), {"address_family": socket.AF_INET6 if ":" in host else socket.AF_INET})
        self.server = server((host, port), handler)  # OSError (port in use) before the run starts
        self.server.daemon_threads = True
        self.thread = threading.Thread(target=self.server.serve_forever, name="funnels-serve", daemon=True)

    @property
    def url(self) -> str:
        host, port = self.server.server_address[:2]
        return f"http://{'[' + host + ']' if ':' in host else host}:{port}/"

    def start(self) -> LiveServer:
        self.thread.start()
        return self

    def close(self, linger_s: float = LINGER_S) -> None:
        time.sleep(linger_s)
        self.server.shutdown()
        self.server.server_close()


class _Handler(BaseHTTPRequestHandler):
    live: LiveRun

    def log_message(self, format: str, *args: Any) -> None:
        """Quiet: stdout carries the run's progress, not the server's requests."""

    def do_GET(self) -> None:
        path = self.path.split("?", 1)[0]
        if path == "/":
            self._send("text/html; charset=utf-8", replay_page(self.live.log(), live=True, log_name="live run"))
        elif path == "/data.json":  # the page's data, and its summary once the run has ended
            log = self.live.log()
            data = {**replay_data(log, []), "summary_html": summary_html(log) if log.end else ""}
            self._send("application/json", json.dumps(finite(data), separators=(",", ":"), allow_nan=False))
        elif path == "/events":
            self._events()
        else:
            self.send_error(404, "the live page serves /, /data.json and /events")

    def _send(self, kind: str, text: str) -> None:
        body = text.encode()
        self.send_response(200)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _events(self) -> None:
        """`tick` whenever records were added, `end` once the run has ended; a comment line each second keeps
        the stream open (and tells a closed page from an open one)."""
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        seen = 0
        try:
            while True:
                count = self.live.wait(seen, timeout_s=1.0)
                if self.live.ended:
                    self.wfile.write(b"event: end\ndata: end\n\n")
                    self.wfile.flush()
                    return
                self.wfile.write(f"event: tick\ndata: {count}\n\n".encode() if count > seen else b": waiting\n\n")
                self.wfile.flush()
                seen = count
        except ConnectionError:
            return  # the page was closed
