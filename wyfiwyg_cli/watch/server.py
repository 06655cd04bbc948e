"""The page's server: the standard library's ThreadingHTTPServer on 127.0.0.1 only, with server-sent
events for the updates (one long response a page, which EventSource reconnects by itself). That is
all a page on one machine needs: no framework, no websocket, nothing to install.

It serves a fixed table of addresses (the page, its script, the event stream, the camera frames) and
nothing else: no address is ever turned into a path on disk."""

from __future__ import annotations

import contextlib
import math
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from urllib.parse import parse_qs, urlsplit

from wyfiwyg_cli.base.errors import OutputError
from wyfiwyg_cli.base.fileio import dumps_strict_json
from wyfiwyg_cli.watch.replan import Hub

HOST = "127.0.0.1"
HEARTBEAT_S = 15.0  # a comment line this often: a page that has gone is found out by the write failing
STATIC = {"/": ("index.html", "text/html; charset=utf-8"), "/watch.js": ("watch.js", "text/javascript; charset=utf-8")}


class BadRequest(Exception):
    pass


class _Server(ThreadingHTTPServer):
    # The listen backlog: the standard library's 5 kept a hundred pages connecting at once (a browser's
    # reconnects, a wall of screens) waiting 20-30 s for their SYNs to be retried.
    request_queue_size = 128


def _static() -> dict[str, tuple[bytes, str]]:
    folder = resources.files("wyfiwyg_cli.watch") / "static"
    return {route: ((folder / name).read_bytes(), kind) for route, (name, kind) in STATIC.items()}


class WatchServer:
    """Serves `hub`'s sections on 127.0.0.1:`port` (0: any free port) from a thread of its own."""

    def __init__(self, hub: Hub, port: int):
        self.hub = hub
        self.static = _static()
        handler = type("Handler", (_Handler,), {"app": self})
        try:
            self.httpd = _Server((HOST, port), handler)
        except OSError as exc:
            raise OutputError(f"--port {port}: cannot serve on {HOST}:{port}: {exc.strerror} (another program "
                              "uses it? give another --port, or 0 for any free one)") from None
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]
        self._thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.1},
                                        name="wyfiwyg-serve", daemon=True)

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.port}/"

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self.hub.close()  # ends the event streams
        if self._thread.is_alive():  # (shutdown waits for a serve_forever that never started)
            self.httpd.shutdown()
        self.httpd.server_close()


class _Handler(BaseHTTPRequestHandler):
    app: WatchServer
    server_version = "wyfiwyg-watch"

    def log_message(self, format, *args) -> None:  # noqa: A002 - the base class's name
        pass  # the terminal is for the shots' news, not for every frame the page asks for

    def handle(self) -> None:
        with contextlib.suppress(ConnectionError, TimeoutError):  # the page went away mid-answer
            super().handle()

    def do_GET(self) -> None:  # noqa: N802 - the base class's name
        # A page on another site that got its name to resolve to 127.0.0.1 (DNS rebinding) names itself.
        if self.headers.get("Host") not in (f"{HOST}:{self.app.port}", f"localhost:{self.app.port}"):
            self._send(HTTPStatus.FORBIDDEN, b"forbidden\n", "text/plain")
            return
        url = urlsplit(self.path)
        try:
            if url.path in self.app.static:
                self._send(HTTPStatus.OK, *self.app.static[url.path])
            elif url.path == "/events":
                self._events()
            elif url.path in ("/frame", "/keyframe"):
                self._frame(url.path, parse_qs(url.query))
            else:
                self._send(HTTPStatus.NOT_FOUND, b"not found\n", "text/plain")
        except BadRequest as exc:
            self._send(HTTPStatus.BAD_REQUEST, f"{exc}\n".encode(), "text/plain")
        except (ConnectionError, TimeoutError):
            raise
        except Exception as exc:  # noqa: BLE001 - one bad answer never ends the server, nor prints a traceback
            self._send(HTTPStatus.INTERNAL_SERVER_ERROR, f"internal error: {type(exc).__name__}: {exc}\n".encode(),
                       "text/plain")

    def _send(self, status: HTTPStatus, body: bytes, kind: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _frame(self, route: str, query: dict) -> None:
        sections = self.app.hub.sections
        index = _number(query, "shot", int)
        if not 0 <= index < len(sections):
            raise BadRequest(f"shot: expected 0 to {len(sections) - 1}")
        with self.app.hub.cond:
            frames = sections[index].frames
        if frames is None:
            self._send(HTTPStatus.NOT_FOUND, b"no plan yet\n", "text/plain")
            return
        if route == "/frame":
            body = frames.at_time(_number(query, "t", float))
        else:
            k = _number(query, "k", int)
            if not 0 <= k < len(frames.result.shot.keyframes):
                raise BadRequest("k: no such keyframe")
            view = query.get("view", [""])[0]
            if view not in ("asked", "delivered"):
                raise BadRequest("view: expected asked or delivered")
            body = frames.keyframe(k, view == "delivered")
        self._send(HTTPStatus.OK, body, "image/png")

    def _events(self) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        hub, seen = self.app.hub, {}

        def fresh() -> list:
            return [s for s in hub.sections if seen.get(s.index) != s.version]

        while True:
            with hub.cond:
                hub.cond.wait_for(lambda: hub.closed or fresh(), timeout=HEARTBEAT_S)
                if hub.closed:
                    return
                states = [s.state() for s in fresh()]
                seen.update((s["index"], s["version"]) for s in states)
            chunks = [f"data: {dumps_strict_json(s)}\n\n" for s in states] or [": still here\n\n"]
            self.wfile.write("".join(chunks).encode())
            self.wfile.flush()


def _number(query: dict, key: str, kind):
    try:
        value = kind(query[key][0])
    except (KeyError, ValueError) as exc:
        raise BadRequest(f"{key}: expected a number") from exc
    if not math.isfinite(value):
        raise BadRequest(f"{key}: expected a finite number")
    return value
