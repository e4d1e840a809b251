"""Serving the studio: a token, the address with it, uvicorn on the loopback unless asked otherwise."""

from __future__ import annotations

import asyncio
import errno
import ipaddress
import secrets
import signal
import socket
import threading
import webbrowser
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from terravolve.core.errors import BusyError, TerravolveError
from terravolve.core.paths import Layout
from terravolve.render.settings import RenderSettings

LOOPBACK = "127.0.0.1"
DEFAULT_PORT = 8765
#: How long a studio that starts waits for the latest generation's sheets before it shows its
#: address (a generation of hundreds of large pictures: the rest are made in the background).
SHEETS_WAIT = 5.0


def new_token() -> str:
    """A fresh random token for one studio session."""
    return secrets.token_urlsafe(24)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def studio_url(host: str, port: int, token: str) -> str:
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/?token={token}"


def listening_socket(host: str, port: int) -> socket.socket:
    """A socket bound to ``host``:``port`` (0: any free port) and listening, made before the address
    is printed or opened, so a busy port fails first, on one line, and no browser is sent to
    another studio.

    Raises:
        BusyError: the port is taken (another studio, say), or the address is not this machine's.
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    # IPPROTO_TCP named: asyncio sets TCP_NODELAY only on connections whose socket says so (with
    # proto 0, Nagle's algorithm held each answer's last part for the browser's delayed ACK: 40 ms)
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.bind((host, port))
        sock.listen(128)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise BusyError(f"port {port} on {host} is in use (another studio?): give another with "
                            "--port, or --port 0 for any free one") from None
        raise BusyError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    return sock


#: How many ports after a busy default one a studio tries before it takes any free one.
NEXT_PORTS = 10


def first_free_socket(host: str, port: int) -> tuple[socket.socket, bool]:
    """A socket listening on ``port``, or, when that one is busy, on one of the next NEXT_PORTS,
    else on any free port; with whether it is on ``port`` itself.

    Raises:
        BusyError: the address is not this machine's (no port of it can be listened on).
    """
    try:
        return listening_socket(host, port), True
    except BusyError:
        if not 0 < port:
            raise
    for other in [*range(port + 1, min(port + NEXT_PORTS, 65535) + 1), 0]:
        try:
            return listening_socket(host, other), False
        except BusyError:
            if other == 0:
                raise
    raise AssertionError("unreachable")  # pragma: no cover - the loop ends on port 0


def free_port(host: str) -> int:
    """A port nobody listens on now (for ``--port 0``)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def serve(layout: Layout, *, host: str = LOOPBACK, port: int = DEFAULT_PORT, open_browser: bool = True,
          render: RenderSettings = RenderSettings(), echo: Callable[[str], None] = print,
          any_port: bool = False, warn: Callable[[str], None] = print, quiet: bool = False) -> None:
    """Run the studio until interrupted; prints (and opens) its address with the token
    (``quiet``: the address alone, the command's own output, as a script reads it).

    A busy ``port`` is an error (BusyError, before anything is printed), unless ``any_port``
    (the port was not asked for: another studio has the default one): then the next free
    port is taken, and ``warn`` says so."""
    import uvicorn

    from terravolve.studio.app import create_app

    layout.latest_generation()  # a folder without a run fails here, with the CLI's message
    # a busy port fails here (or another is taken), before any address is shown
    sock, asked = first_free_socket(host, port) if any_port else (listening_socket(host, port), True)
    if not asked:
        warn(f"terravolve: warning: port {port} is in use (another studio?); this one listens on "
             f"{sock.getsockname()[1]} (--port chooses)")
    port = int(sock.getsockname()[1])
    token = new_token()
    app = create_app(layout, token, render, host=host)
    # the first page's work done before its address is shown, so it comes at once: the latest
    # generation's sheets of thumbnails made (beside the page's own work, for SHEETS_WAIT at most),
    # so its grid never waits for each picture instead
    making = app.state.sheets.prepare_soon(layout.latest_generation())
    # the first page (the latest generation's) answered once, through the whole application (the token's
    # check, the routing, a worker thread, the templates): the modules a request needs imported,
    # the genomes read
    try:
        asyncio.run(answer_once(app, "/", f"token={token}"))
    except TerravolveError:  # a run file's problem: the page itself tells it
        pass
    if making is not None:
        making.join(SHEETS_WAIT)
    # uvicorn's own lines would show the address without its token: only its warnings are shown
    config = uvicorn.Config(app, host=host, port=port, log_level="warning", access_log=False)
    config.load()  # its protocol modules imported now: the browser's first request is not kept waiting
    server = uvicorn.Server(config)
    url = studio_url(host, port, token)
    echo(url if quiet else f"the studio of {layout.root.resolve()} is at {url}")
    if open_browser:
        webbrowser.open(url)
    previous = _exit_on_sigterm()
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
        app.state.breeder.stop()
        end_render_workers()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


async def answer_once(app: Any, path: str, query: str) -> int:
    """The status of the application's answer to a GET of ``path?query`` from the loopback (the
    answer itself is dropped): a request made in the process, as a browser's would be."""
    scope: dict[str, Any] = {"type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1", "method": "GET",
                    "scheme": "http", "path": path, "raw_path": path.encode(), "query_string": query.encode(),
                    "root_path": "", "headers": [(b"host", LOOPBACK.encode())],
                    "client": (LOOPBACK, 0), "server": (LOOPBACK, 0)}
    status = 0

    async def receive() -> dict[str, Any]:
        return {"type": "http.request", "body": b"", "more_body": False}

    async def send(message: dict[str, Any]) -> None:
        nonlocal status
        if message["type"] == "http.response.start":
            status = int(message["status"])

    await app(scope, receive, send)
    return status


def _terminated(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def _exit_on_sigterm() -> Any:
    """Make SIGTERM end the studio as an exit that runs its clean-up, and return the handler it
    replaced (None off the main thread, where no handler can be set).

    uvicorn shuts down gracefully on SIGTERM, then restores the handler it found and raises the
    signal again: with the default one, the process died there, before its render workers were
    ended (loky's resource tracker then warned of leaked semaphores and folders).
    """
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _terminated)


def end_render_workers() -> None:
    """End the render workers a breed of this process started (joblib keeps its loky pool for
    reuse), so none outlives the studio and no semaphore of theirs is left behind."""
    from terravolve.render.backends import shutdown_local_workers

    shutdown_local_workers()


@contextmanager
def serving_in_thread(app: Any, host: str = LOOPBACK) -> Iterator[int]:
    """Serve ``app`` with uvicorn in a thread on a free port (tests, benchmarks); yields the port."""
    import uvicorn

    port = free_port(host)
    server = uvicorn.Server(uvicorn.Config(app, host=host, port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, name="studio-server", daemon=True)
    thread.start()
    while not server.started:
        thread.join(0.05)
        if not thread.is_alive():
            raise RuntimeError(f"the studio did not start on {host}:{port}")
    try:
        yield port
    finally:
        server.should_exit = True
        thread.join(10)
        end_render_workers()
