"""meshcat's server, listening on 127.0.0.1 only and answering only to its own name.

meshcat's own server puts its URL on 127.0.0.1 but lets Tornado listen on every interface,
and answers any ``Host``: a page of another site whose name was re-pointed at 127.0.0.1
(DNS rebinding) could read the live scene over its websocket. This entry point pins the
listening address and refuses (403) every request, page or websocket, whose ``Host`` is
not 127.0.0.1 or localhost. :class:`mmagents.viz.Viewer` runs it as
``python -m mmagents.viz._server``.
"""

from __future__ import annotations

from typing import Any

import tornado.web
from meshcat.servers import zmqserver

LOCALHOST = "127.0.0.1"
#: The names a request may give in its Host header.
HOSTS = frozenset({LOCALHOST, "localhost"})
_listen = tornado.web.Application.listen


def _listen_on_localhost(
    self: tornado.web.Application, port: int, address: str = "", **kwargs: Any
) -> Any:
    return _listen(self, port, address=LOCALHOST, **kwargs)


def _refuse_other_hosts(self: tornado.web.RequestHandler) -> None:
    """Before any handler (the page's files, the websocket): 403 for another Host."""
    if self.request.host_name not in HOSTS:
        raise tornado.web.HTTPError(403)


if __name__ == "__main__":
    tornado.web.Application.listen = _listen_on_localhost  # type: ignore[method-assign,assignment]
    tornado.web.RequestHandler.prepare = _refuse_other_hosts  # type: ignore[method-assign]
    zmqserver.main()
