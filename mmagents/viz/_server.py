"""meshcat's server, listening on 127.0.0.1 only.

meshcat's own server puts its URL on 127.0.0.1 but lets Tornado listen on every interface;
this entry point pins the listening address. :class:`mmagents.viz.Viewer` runs it as
``python -m mmagents.viz._server``.
"""

from __future__ import annotations

from typing import Any

import tornado.web
from meshcat.servers import zmqserver

LOCALHOST = "127.0.0.1"
_listen = tornado.web.Application.listen


def _listen_on_localhost(
    self: tornado.web.Application, port: int, address: str = "", **kwargs: Any
) -> Any:
    return _listen(self, port, address=LOCALHOST, **kwargs)


if __name__ == "__main__":
    tornado.web.Application.listen = _listen_on_localhost  # type: ignore[method-assign,assignment]
    zmqserver.main()
