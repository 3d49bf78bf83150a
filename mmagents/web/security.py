"""What every answer of the app carries against another site's page, and who may ask.

The app serves one user on 127.0.0.1, but that user's browser also runs other sites'
pages. Two rules keep those pages out:

- **Nothing the app renders is another origin's to ask for.** A request under ``/api/``
  sent by another site's page (the browser says so in ``Sec-Fetch-Site``, or names its
  page in ``Origin``) is refused with 403 before it reaches a route, GETs as well as
  POSTs: a link or an ``<iframe>`` on another site cannot make the app render a scene
  from text it chose. Typing the address, or following a bookmark, is allowed
  (``Sec-Fetch-Site: none``), and so are clients that are not browsers (no such header).
- **Every answer says what may run in it.** ``Content-Security-Policy``: the page's own
  script and style files only, no inline script, no inline event handler, no plugin, no
  framing by any page (``frame-ancestors 'none'``, and ``X-Frame-Options: DENY``);
  ``X-Content-Type-Options: nosniff`` and ``Referrer-Policy: no-referrer``. The viewer's
  pages (``/api/scene.html``, ``/api/runs/ID/animation.html``) set their own policy:
  only their own inline scripts, by hash (:func:`mmagents.viz.viewer.page_policy`), framed
  by the app's page alone (``frame-ancestors 'self'``, ``X-Frame-Options: SAMEORIGIN``).
"""

from __future__ import annotations

import json
from urllib.parse import urlsplit

from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: The app's page and everything else it serves but the viewer's pages.
PAGE_POLICY = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
    "connect-src 'self'; frame-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'"
)
#: Headers every answer carries (a route may set its own policy and framing first).
HEADERS = {
    "content-security-policy": PAGE_POLICY,
    "x-frame-options": "DENY",
    "x-content-type-options": "nosniff",
    "referrer-policy": "no-referrer",
    "cross-origin-opener-policy": "same-origin",
}
#: ``Sec-Fetch-Site`` values that come from the app's own page or from the user.
OWN_SITES = frozenset({"same-origin", "none"})


def foreign(headers: dict[str, str]) -> str | None:
    """Why a request comes from another site's page, or None if it does not.

    Args:
        headers: the request's headers, names in lower case.
    """
    site = headers.get("sec-fetch-site")
    if site is not None and site not in OWN_SITES:
        return f"a {site} request"
    origin = headers.get("origin")
    if origin is not None and urlsplit(origin).netloc != headers.get("host"):
        return f"a request from {origin!r}"
    return None


class GuardMiddleware:
    """Refuses ``/api/`` requests from other sites' pages; adds :data:`HEADERS` to answers."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Answer an HTTP request: refused with 403, or passed on with the headers added."""
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        reason = foreign(headers) if scope["path"].startswith("/api/") else None
        if reason is not None:
            body = json.dumps({"error": f"{reason} is refused; use the app's own page"})
            await send(
                {
                    "type": "http.response.start",
                    "status": 403,
                    "headers": _with_defaults([(b"content-type", b"application/json")]),
                }
            )
            await send({"type": "http.response.body", "body": body.encode("utf-8")})
            return

        async def guarded(message: Message) -> None:
            if message["type"] == "http.response.start":
                message = {**message, "headers": _with_defaults(list(message["headers"]))}
            await send(message)

        await self.app(scope, receive, guarded)


def _with_defaults(headers: list[tuple[bytes, bytes]]) -> list[tuple[bytes, bytes]]:
    """``headers`` and each of :data:`HEADERS` that a route did not set itself."""
    present = {name.lower() for name, _ in headers}
    return headers + [
        (name.encode("latin-1"), value.encode("latin-1"))
        for name, value in HEADERS.items()
        if name.encode("latin-1") not in present
    ]
