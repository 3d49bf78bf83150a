"""How the app reads a request: its page, its JSON body within limits, its client's leaving."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any, TypeVar
from urllib.parse import urlsplit

import anyio
import anyio.to_thread
from starlette.requests import Request

from mmagents.foundation.errors import AppError, InvalidInput

T = TypeVar("T")


def page_of(request: Request) -> str:
    """The page a request comes from (its ``X-Page`` header); API clients share one."""
    return request.headers.get("x-page", "api")[:64]


#: The largest request body the app reads [bytes], and the deepest JSON it takes.
MAX_BODY_BYTES = 1 << 20
MAX_JSON_DEPTH = 16


async def _body(request: Request) -> bytes:
    """The request's body, refused (413) past :data:`MAX_BODY_BYTES` before it is read."""
    too_large = AppError(f"the request body is over {MAX_BODY_BYTES} bytes", 413)
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > MAX_BODY_BYTES:
        raise too_large
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_BODY_BYTES:  # sent without a length, or with a false one
            raise too_large
        chunks.append(chunk)
    return b"".join(chunks)


def _depth(value: object) -> int:
    """How deeply a parsed JSON value nests (a scalar: 0), without recursion."""
    deepest, level = 0, [(value, 1)]
    while level:
        item, depth = level.pop()
        children = (
            item.values() if isinstance(item, dict) else item if isinstance(item, list) else ()
        )
        for child in children:
            if isinstance(child, dict | list):
                if depth + 1 > MAX_JSON_DEPTH:
                    return depth + 1
                level.append((child, depth + 1))
        deepest = max(deepest, depth)
    return deepest


async def json_body(request: Request) -> dict[str, Any]:
    """The request's JSON object; only JSON from this origin is taken.

    Raises:
        AppError: not JSON, or sent from another site's page.
    """
    origin = request.headers.get("origin")
    if origin is not None and urlsplit(origin).netloc != request.headers.get("host"):
        raise AppError(f"requests from {origin!r} are refused; use the app's own page", 403)
    if not is_json(request.headers.get("content-type", "")):
        raise AppError("the request body must be JSON (Content-Type: application/json)", 415)
    try:
        data = json.loads(await _body(request) or b"{}")
    except ValueError as exc:
        raise AppError(f"the request body is not JSON: {exc}") from None
    except RecursionError:
        raise AppError(f"the request body is nested more than {MAX_JSON_DEPTH} deep") from None
    if _depth(data) > MAX_JSON_DEPTH:
        raise AppError(f"the request body is nested more than {MAX_JSON_DEPTH} deep")
    if not isinstance(data, dict):
        raise AppError(f"the request body must be a JSON object, not {type(data).__name__}")
    return data


def json_query(field: str, text: str) -> Any:
    """A query parameter's JSON value (``/api/scene.html``'s ``obstacles``).

    Raises:
        InvalidInput: naming ``field``: not JSON, or nested too deep.
    """
    expected = f"JSON nested at most {MAX_JSON_DEPTH} deep"
    try:
        value = json.loads(text)
    except (ValueError, RecursionError):
        raise InvalidInput(field, text, expected) from None
    if _depth(value) > MAX_JSON_DEPTH:
        raise InvalidInput(field, text, expected)
    return value


def is_json(content_type: str) -> bool:
    """Whether a Content-Type is JSON's: its media type in any case, with any parameters.

    ``Application/JSON; charset=utf-8`` is JSON: RFC 9110 makes media types case-insensitive.
    """
    return content_type.split(";")[0].strip().lower() == "application/json"


async def while_connected(
    request: Request, gone: Callable[[], None], function: Callable[..., T], *args: Any
) -> T:
    """``function(*args)`` in a worker thread; ``gone()`` once the client is gone meanwhile.

    The client is gone when it closes its connection (a closed tab, an interrupted script)
    before ``function`` returns. The request's body must have been read: the next message
    the server sends is then ASGI's ``http.disconnect``, as soon as the connection closes.
    """
    outcome: dict[str, Any] = {}

    async def watch() -> None:
        while (await request.receive())["type"] != "http.disconnect":
            pass
        gone()

    async def run() -> None:
        try:
            outcome["result"] = await anyio.to_thread.run_sync(function, *args)
        except Exception as exc:  # raised as it is below, not in an ExceptionGroup
            outcome["error"] = exc
        finally:
            group.cancel_scope.cancel()  # the watch ends with the function

    async with anyio.create_task_group() as group:
        group.start_soon(watch)
        group.start_soon(run)
    if "error" in outcome:
        raise outcome["error"]
    return outcome["result"]
