"""``mmagents app``: the paper's simulator window (its Figure 6) as a local web page.

Set a task up, run the agents, watch the robot in an embedded meshcat scene, plot f_Obj,
run the footstep study, and download what came out. Served by Starlette on uvicorn, on
127.0.0.1 only; needs ``pip install 'mmagents[app]'``.

    >>> from mmagents.web import serve
    >>> serve(port=8765)  # doctest: +SKIP
"""

from __future__ import annotations

import errno
import socket
from collections.abc import Callable
from types import FrameType

from mmagents.foundation.errors import AppUnavailable, InvalidInput

#: The only address the app listens on.
HOST = "127.0.0.1"
INSTALL_HINT = "pip install 'mmagents[app]'"


def bind(port: int) -> socket.socket:
    """A listening TCP socket on 127.0.0.1:``port`` (0: a free port).

    Raises:
        InvalidInput: the port is not 0-65535, or it is taken.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise InvalidInput("port", port, "a TCP port, 1-65535 (0: any free port)")
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((HOST, port))
    except OSError as exc:
        sock.close()
        reason = "in use" if exc.errno == errno.EADDRINUSE else exc.strerror
        raise InvalidInput("port", port, f"a free TCP port ({port} is {reason})") from None
    sock.listen(128)
    return sock


#: How long a stopping app waits for its requests to end once their jobs are cancelled [s].
SHUTDOWN_GRACE_S = 1


def serve(
    port: int = 8765,
    on_ready: Callable[[str], None] | None = None,
    idle_cancel_s: float | None = None,
) -> None:
    """Serve the app on http://127.0.0.1:``port``/ until interrupted.

    SIGTERM or SIGINT cancels the running solves and studies at once (their worker
    processes are stopped), so the app exits within about a second, not when they end.

    Args:
        port: the TCP port; 0 picks a free one.
        on_ready: called with the page's URL once the socket listens.
        idle_cancel_s: cancel a study nobody asked about for this long [s] (default
            :data:`mmagents.web.jobs.IDLE_CANCEL_S`; ``inf``: never).

    Raises:
        AppUnavailable: Starlette or uvicorn is missing.
        InvalidInput: the port is taken or out of range, or ``idle_cancel_s`` is not > 0.
    """
    try:
        import uvicorn

        from mmagents.batches.executor import stop_workers
        from mmagents.web.jobs import IDLE_CANCEL_S
        from mmagents.web.routes import create_app
    except ImportError as exc:
        raise AppUnavailable(
            f"the app needs {exc.name}, which is not installed: {INSTALL_HINT}"
        ) from None
    idle = IDLE_CANCEL_S if idle_cancel_s is None else idle_cancel_s
    if isinstance(idle, bool) or not isinstance(idle, int | float) or not idle > 0:
        raise InvalidInput("idle_cancel_s", idle, "a time > 0 [s] (inf: never)")
    sock = bind(port)
    url = f"http://{HOST}:{sock.getsockname()[1]}/"
    app = create_app(idle_cancel_s=float(idle))
    pages = app.state.mmagents.pages

    class Server(uvicorn.Server):
        def handle_exit(self, sig: int, frame: FrameType | None) -> None:
            pages.stop()  # the jobs end at their next round or cell, their requests answer
            stop_workers()
            super().handle_exit(sig, frame)

    config = uvicorn.Config(
        app, log_level="warning", lifespan="on", timeout_graceful_shutdown=SHUTDOWN_GRACE_S
    )
    server = Server(config)
    if on_ready is not None:
        on_ready(url)
    server.run(sockets=[sock])


__all__ = ["HOST", "INSTALL_HINT", "AppUnavailable", "bind", "serve"]
