"""Hostile names and hostile pages: nothing a URDF, a scene or another site sends runs script.

The names below are markup that runs script the moment it is parsed as HTML: each test
checks that it arrives as text (shown, escaped, never parsed), in the viewer's pages, the
exported animation and the app's page, in a real browser, and that the app refuses to
render for another site's page.
"""

from __future__ import annotations

import http.server
import re
import threading
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlencode

import pytest

playwright = pytest.importorskip("playwright.sync_api")
httpx = pytest.importorskip("httpx")
pytest.importorskip("starlette")

from tests.conftest import run_cli  # noqa: E402
from tests.test_app import AppServer  # noqa: E402

#: Markup that sets the page's title to "pwned" if it is ever parsed as HTML.
PAYLOAD = '<img src=x onerror="document.title=`pwned`">'
APP_JS = Path(__file__).parents[1] / "mmagents" / "web" / "static" / "app.js"
ROBOT_URDF = Path(__file__).parents[1] / "robots" / "robuter_ulm.urdf"


def xml_attribute(text: str) -> str:
    return (
        text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
    )


def hostile_urdf(folder: Path) -> Path:
    """RobuTER/ULM renamed: the robot and its second joint named with :data:`PAYLOAD`."""
    text = ROBOT_URDF.read_text()
    text = text.replace('<robot name="robuter_ulm">', f'<robot name="{xml_attribute(PAYLOAD)}">')
    text = text.replace('name="ulm_joint2"', f'name="j2 {xml_attribute(PAYLOAD)}"')
    assert text.count("onerror") == 2
    path = folder / "hostile.urdf"
    path.write_text(text)
    return path


def scene_text() -> str:
    """A box named with :data:`PAYLOAD`, around the robot (so its start is in collision)."""
    name = PAYLOAD.replace('"', '\\"')
    return f'[[box]]\nname = "{name}"\nsize = [4000, 4000, 4000]\nposition = [0, 0, 0]\n'


@pytest.fixture(scope="module")
def server() -> Iterator[AppServer]:
    app = AppServer()
    yield app
    app.close()


@pytest.fixture
def tab(browser) -> Iterator[object]:
    context = browser.new_context()
    page = context.new_page()
    page.violations = []
    page.on("console", lambda m: page.violations.append(m.text) if m.type == "error" else None)
    yield page
    context.close()


def test_app_js_builds_no_markup_from_data() -> None:
    source = APP_JS.read_text()
    for sink in ("innerHTML", "outerHTML", "insertAdjacentHTML", "document.write"):
        assert sink not in source, f"app.js uses {sink}"


def test_a_scene_object_named_with_markup_runs_nothing_in_the_scene_page(server, tab) -> None:
    query = urlencode({"robot": "robuter_ulm", "scene_text": scene_text()})
    answer = server.client.get(f"/api/scene.html?{query}")
    assert answer.status_code == 200, answer.text
    assert PAYLOAD not in answer.text
    assert "&lt;img src=x onerror=" in answer.text
    policy = answer.headers["content-security-policy"]
    assert "frame-ancestors 'self'" in policy and "'unsafe-inline'" not in policy.split(";")[1]
    assert answer.headers["x-frame-options"] == "SAMEORIGIN"
    assert answer.headers["x-content-type-options"] == "nosniff"
    # In a browser, opened as a link is opened: the banner shows the name as text.
    tab.goto(f"{server.url}api/scene.html?{query}")
    banner = tab.locator("#mmagents-banner")
    banner.wait_for(timeout=60_000)
    assert PAYLOAD in banner.inner_text()
    assert tab.locator("#mmagents-banner img").count() == 0
    tab.locator("canvas").first.wait_for(timeout=60_000)  # meshcat's scripts ran
    tab.wait_for_timeout(500)
    assert tab.title() != "pwned"
    assert tab.violations == []  # the page's own scripts do all they need within its policy


def test_the_scene_page_is_refused_to_another_sites_link_or_frame(server, tab) -> None:
    query = urlencode({"robot": "robuter_ulm", "scene_text": scene_text()})
    for headers in ({"Sec-Fetch-Site": "cross-site"}, {"Sec-Fetch-Site": "same-site"}):
        answer = server.client.get(f"/api/scene.html?{query}", headers=headers)
        assert answer.status_code == 403
        assert "use the app's own page" in answer.json()["error"]
    answer = server.client.get("/api/robots", headers={"Origin": "http://evil.example"})
    assert answer.status_code == 403
    # Another origin (another port of this machine) frames the link: the browser gets 403.
    attacker = f'<iframe id="f" src="{server.url}api/scene.html?{query}"></iframe>'

    class Page(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.end_headers()
            self.wfile.write(attacker.encode())

        def log_message(self, *_: object) -> None:
            pass

    other = http.server.HTTPServer(("127.0.0.1", 0), Page)
    threading.Thread(target=other.serve_forever, daemon=True).start()
    try:
        statuses = []
        tab.on("response", lambda r: statuses.append(r.status) if "scene.html" in r.url else None)
        tab.goto(f"http://127.0.0.1:{other.server_port}/")
        tab.wait_for_timeout(1500)
        assert statuses == [403]
        assert tab.title() != "pwned"
    finally:
        other.shutdown()
        other.server_close()


def test_every_answer_carries_the_policy_headers(server) -> None:
    for path in ("/", "/static/app.js", "/api/robots", "/api/tasks"):
        answer = server.client.get(path)
        assert answer.status_code == 200
        policy = answer.headers["content-security-policy"]
        assert "frame-ancestors 'none'" in policy
        assert re.search(r"script-src 'self'(;|$)", policy)
        assert answer.headers["x-frame-options"] == "DENY"
        assert answer.headers["x-content-type-options"] == "nosniff"
    # The app's own page still drives its API (Sec-Fetch-Site: same-origin).
    same = server.client.get("/api/robots", headers={"Sec-Fetch-Site": "same-origin"})
    assert same.status_code == 200


def test_a_urdf_named_with_markup_runs_nothing_in_the_app(server, browser, tmp_path) -> None:
    urdf = hostile_urdf(tmp_path)
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    tab = context.new_page()
    try:
        tab.goto(server.url)
        tab.wait_for_selector("body[data-ready=true]", timeout=60_000)
        tab.fill("#robot-path", str(urdf))
        tab.dispatch_event("#robot-path", "change")
        tab.locator("#robot-summary", has_text="onerror").wait_for(timeout=60_000)
        # Not the paper's robot by name: its task is cleared, the same target typed in.
        tab.fill('#solve-form [name="target"]', "-2408 -108 1472")
        tab.fill('#solve-form [name="config"]', "0 60 0 0 32 0")
        tab.select_option('select[name="policy"]', "exact")
        tab.click("#run")
        tab.wait_for_selector("#result:not([hidden])", timeout=180_000)
        legend = tab.locator("#plot .legend .agent").all_inner_texts()
        assert f"j2 {PAYLOAD}" in legend
        assert tab.locator("#plot img").count() == 0
        scene = tab.frame_locator("#scene")
        banner = scene.locator("#mmagents-banner")
        banner.wait_for(timeout=60_000)
        assert banner.inner_text().startswith(f"{PAYLOAD}:")
        assert scene.locator("#mmagents-banner img").count() == 0
        assert tab.title() != "pwned"
        assert tab.frames[1].title() != "pwned"
    finally:
        context.close()


def test_an_exported_animation_of_a_hostile_urdf_runs_nothing(tab, tmp_path) -> None:
    urdf = hostile_urdf(tmp_path)
    out = tmp_path / "out.html"
    target = ("--target", "-2408", "-108", "1472", "--config", "0", "60", "0", "0", "32", "0")
    result = run_cli("solve-target", "--robot", str(urdf), *target, "--html", str(out))
    assert result.returncode == 0, result.stderr
    page = out.read_text()
    assert PAYLOAD not in page
    assert 'http-equiv="Content-Security-Policy"' in page
    tab.goto(out.as_uri())
    banner = tab.locator("#mmagents-banner")
    banner.wait_for(timeout=60_000)
    assert banner.inner_text().startswith(f"{PAYLOAD}:")
    tab.locator("canvas").first.wait_for(timeout=60_000)
    tab.wait_for_timeout(1000)  # the animation plays
    assert tab.title() != "pwned"
    assert tab.violations == []
    # The page's policy is what stops markup that got in: no inline handler may run.
    tab.evaluate(
        "() => { const i = document.createElement('img'); i.src = 'x';"
        " i.setAttribute('onerror', 'document.title=`pwned`'); document.body.append(i); }"
    )
    tab.wait_for_timeout(500)
    assert tab.title() != "pwned"


def test_a_bug_in_a_route_is_a_json_500_with_the_policy_headers(capsys) -> None:
    from starlette.applications import Starlette
    from starlette.middleware import Middleware
    from starlette.routing import Route
    from starlette.testclient import TestClient

    from mmagents.web.render import handled
    from mmagents.web.security import GuardMiddleware

    async def broken(_request: object) -> object:
        raise ZeroDivisionError("the bug")

    app = Starlette(
        routes=[Route("/api/broken", handled(broken))], middleware=[Middleware(GuardMiddleware)]
    )
    answer = TestClient(app).get("/api/broken")
    assert answer.status_code == 500
    assert answer.json() == {"error": "internal error: ZeroDivisionError: the bug"}
    assert "frame-ancestors 'none'" in answer.headers["content-security-policy"]
    assert answer.headers["x-content-type-options"] == "nosniff"
    assert "ZeroDivisionError: the bug" in capsys.readouterr().err  # the traceback, logged


def test_the_live_viewer_answers_only_to_its_own_name() -> None:
    """DNS rebinding: another site's name re-pointed at 127.0.0.1 gets 403, page and websocket."""
    from mmagents import Robot
    from mmagents.viz import Viewer

    with Viewer(Robot.load("robuter_ulm")) as viewer:
        url = viewer.url
        port = int(url.split(":")[2].split("/")[0])
        own = httpx.get(url, timeout=30)
        assert own.status_code == 200 and "<html" in own.text.lower()
        assert httpx.get(url.replace("127.0.0.1", "localhost"), timeout=30).status_code == 200
        for host in (f"evil.example:{port}", "evil.example", f"127.0.0.1.nip.io:{port}"):
            page = httpx.get(url, headers={"Host": host}, timeout=30)
            assert page.status_code == 403, host
        upgrade = {
            "Host": f"evil.example:{port}",
            "Origin": f"http://evil.example:{port}",
            "Connection": "Upgrade",
            "Upgrade": "websocket",
            "Sec-WebSocket-Version": "13",
            "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
        }
        socket = httpx.get(f"http://127.0.0.1:{port}/", headers=upgrade, timeout=30)
        assert socket.status_code == 403
        upgrade["Host"] = upgrade["Origin"] = f"127.0.0.1:{port}"
        upgrade["Origin"] = f"http://127.0.0.1:{port}"
        assert (
            httpx.get(f"http://127.0.0.1:{port}/", headers=upgrade, timeout=30).status_code == 101
        )
