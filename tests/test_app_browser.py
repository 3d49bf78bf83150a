"""The app's page end to end: Playwright driving Debian's chromium against `mmagents app`."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest

playwright = pytest.importorskip("playwright.sync_api")
pytest.importorskip("starlette")

from tests.conftest import run_cli, third_party_path  # noqa: E402
from tests.test_app import AppServer, cli_json, without_time  # noqa: E402


@pytest.fixture(scope="module")
def server() -> Iterator[AppServer]:
    app = AppServer()
    yield app
    app.close()


@pytest.fixture
def page(browser, server):
    """The app's page, loaded, with every console error and uncaught exception collected."""
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    tab = context.new_page()
    tab.problems = []
    tab.on("console", lambda m: tab.problems.append(m.text) if m.type == "error" else None)
    tab.on("pageerror", lambda e: tab.problems.append(f"uncaught: {e}"))
    tab.goto(server.url)
    tab.wait_for_selector("body[data-ready=true]", timeout=60_000)
    yield tab
    context.close()


def test_task_3_with_exact_footsteps(page, server) -> None:
    expected = cli_json("--task", "3", "--footsteps", "exact")
    assert page.input_value("#task") == "3"
    page.select_option('select[name="policy"]', "exact")
    page.click("#run")
    page.wait_for_selector("#result:not([hidden])", timeout=120_000)
    row = page.inner_text('#result-table tr[data-row="Status"] td')
    assert row == f"{expected['status']} (target reached)"
    f_obj = page.inner_text('#result-table tr[data-row="f_Obj"] td')
    assert f_obj == (f"{expected['f_obj_init_mm']:.3f} mm → {expected['f_obj_mm']:.3f} mm (ε 1 mm)")
    moves = page.inner_text('#result-table tr[data-row="Moves per agent"] td')
    assert moves == ", ".join(f"{a} {n}" for a, n in expected["moves"].items())
    assert page.inner_text('#result-table tr[data-row="Failed agents"] td') == "none"
    # The plot: one point at the start and one after each accepted move.
    points = page.get_attribute("#fobj-plot polyline.fobj", "points").split()
    assert len(points) == expected["iterations"] + 1
    assert page.locator("#fobj-plot line.epsilon").count() == 1
    # The embedded meshcat scene plays this run's animation and draws into a canvas.
    run = server.client.get("/api/runs").json()["runs"][-1]
    assert page.get_attribute("#scene", "src") == f"/api/runs/{run}/animation.html"
    scene = page.frame_locator("#scene")
    scene.locator("canvas").first.wait_for(timeout=60_000)
    assert "target reached" in scene.locator("#mmagents-banner").inner_text()
    links = page.locator("#downloads a")
    assert [links.nth(i).inner_text() for i in range(links.count())] == [
        "Solution (JSON)",
        "animation (HTML)",
        "trajectory (JSON, timed)",
        "trace (JSON lines)",
        "Figure 4 (PNG)",
    ]
    # The motion timed: positions and velocities over time, a line a coordinate (the base's
    # x, y and theta, then the six joints), and the download solve-target --trajectory writes.
    page.wait_for_selector("#motion-panel:not([hidden])", timeout=60_000)
    for chart in ("#motion-positions", "#motion-velocities"):
        assert page.locator(f"{chart} polyline").count() == 9
    names = page.locator("#motion-plot .legend .agent").all_inner_texts()
    assert names[:3] == ["base_x", "base_y", "base_theta"] and len(names) == 9
    motion = server.client.get(f"/api/runs/{run}/motion").json()
    assert f"{motion['duration_s']:.2f} s over" in page.inner_text("#motion-note")
    with page.expect_download() as timed:
        links.nth(2).click()
    assert timed.value.suggested_filename == "trajectory.json"
    # Under the plot, the agent of every accepted move; the legend names them in order.
    assert page.locator("#agent-strip rect").count() == expected["iterations"]
    legend = page.locator("#plot .legend .agent").all_inner_texts()
    assert sorted(legend) == sorted(expected["moves"])
    page.click("#messages summary")
    page.wait_for_function(
        "() => document.querySelector('#figure4').naturalWidth > 100", timeout=60_000
    )
    with page.expect_download() as download:
        links.nth(0).click()
    assert download.value.suggested_filename == "solution.json"
    page.wait_for_timeout(500)
    assert page.problems == []


def refused(page, server, field: str, text: str) -> str:
    """Type ``text`` into ``field`` and Run: the error shown beside it, with no run made."""
    runs_before = server.client.get("/api/runs").json()["runs"]
    page.fill(f'#solve-form input[name="{field}"]', text)
    page.click("#run")
    error = page.locator(f'.error[data-form="solve"][data-field="{field}"]')
    error.wait_for(state="visible", timeout=30_000)
    assert server.client.get("/api/runs").json()["runs"] == runs_before
    return error.inner_text()


def test_a_bad_target_shows_its_error_and_nothing_runs(page, server) -> None:
    error = refused(page, server, "target", "1 2")
    cli = run_cli("solve-target", "--target", "1", "2")
    assert cli.returncode == 2  # the same complaint, in the CLI's words
    assert cli.stderr == f"error: {error.replace('invalid target:', 'invalid --target:')}\n"
    assert error == "invalid target: '1,2'; expected 3 numbers [mm]"
    assert page.is_hidden("#result")
    # Fixed, the same form runs.
    page.fill('#solve-form input[name="target"]', "-330 -630 1080")
    page.select_option('select[name="policy"]', "exact")
    page.click("#run")
    page.wait_for_selector("#result:not([hidden])", timeout=120_000)
    assert page.inner_text('.error[data-form="solve"][data-field="target"]') == ""


def test_a_small_study_finishes_and_shows_its_tables(page) -> None:
    page.click("#tab-study")
    page.fill('#study-form input[name="footsteps"]', "1 5")
    for task in ("2", "3", "4", "5"):
        page.uncheck(f'#study-form input[name="task"][value="{task}"]')
    page.uncheck('#study-form input[name="case"][value="base"]')
    page.fill('#study-form input[name="workers"]', "1")
    page.click("#run-study")
    page.wait_for_selector("#study-results:not([hidden])", timeout=300_000)
    status = page.inner_text("#study-status")
    assert status.startswith("done: 16 cells; selected {")
    tables = page.locator("#study-tables table")
    assert tables.count() == 4  # Tables 3, 4, 5 and 6
    assert "Table 3: Selection of the best Joint footstep" in page.inner_text("#study-tables")
    header = [t.strip() for t in tables.nth(0).locator("th").all_inner_texts()]
    assert header[:4] == ["Footsteps", "", "Task 1", "Sub-total"]
    widths = page.eval_on_selector_all("#study-figures img", "els => els.map(e => e.naturalWidth)")
    assert len(widths) == 2 and min(widths) > 100
    csv_link = page.locator("#study-downloads a", has_text="results (CSV)")
    with page.expect_download() as download:
        csv_link.click()
    assert download.value.suggested_filename == "results.csv"
    assert page.problems == []


def test_a_long_solve_shows_progress_and_cancels(page, server) -> None:
    page.select_option("#task", "2")
    page.fill('#solve-form input[name="steps"]', "0.001 0.01 0.001")  # some 470,000 rounds
    page.fill('#solve-form input[name="max_iterations"]', "1000000")
    page.click("#run")
    page.wait_for_function(
        "() => document.querySelector('#solve-progress').textContent.startsWith('solving: ')",
        timeout=60_000,
    )
    assert page.is_disabled("#run") and page.is_enabled("#cancel")
    assert " iterations, f_Obj " in page.inner_text("#solve-progress")
    page.click("#cancel")
    general = page.locator('.error.general[data-form="solve"]')
    general.wait_for(state="visible", timeout=30_000)
    assert general.inner_text() == "the solve was cancelled"
    assert page.is_enabled("#run") and page.is_disabled("#cancel")
    assert server.client.get("/api/progress").json() == {"kind": None}


def test_a_robot_with_two_arms_asks_for_its_frame(page) -> None:
    page.select_option("#robot-choice", label="pr2_description/urdf/pr2.urdf")
    error = page.locator('.error[data-form="robot"][data-field="ee_frame"]')
    error.wait_for(state="visible", timeout=60_000)
    assert error.inner_text().startswith("pr2 has several plausible end-effector frames: ")
    offered = page.eval_on_selector_all("#frames option", "els => els.map(e => e.value)")
    assert offered == ["l_gripper_tool_frame", "r_gripper_tool_frame"]
    page.fill("#ee-frame", "r_gripper_tool_frame")
    page.press("#ee-frame", "Enter")
    page.wait_for_function(
        "() => document.querySelector('#robot-summary').textContent.startsWith('pr2: ')",
        timeout=60_000,
    )
    assert "effector frame r_gripper_tool_frame" in page.inner_text("#robot-summary")
    assert error.inner_text() == ""


def test_a_urdf_path_with_an_added_base_solves_on_the_page(page) -> None:
    urdf = str(third_party_path("ur5"))
    expected = cli_json(
        "--robot", urdf, "--mobile-base", "--target", "600", "300", "500", "--footsteps", "exact"
    )  # fmt: skip
    page.fill("#robot-path", urdf)
    page.check("#mobile-base")
    page.wait_for_function(
        "() => (t => t.startsWith('ur5: ') && t.includes('a planar base'))"
        "(document.querySelector('#robot-summary').textContent)",
        timeout=60_000,
    )
    assert page.inner_text("#robot-summary").startswith("ur5: 6 actuated joints")
    assert "a planar base; effector frame tool0" in page.inner_text("#robot-summary")
    page.select_option("#task", "")
    page.fill('#solve-form input[name="target"]', "600 300 500")
    page.select_option('select[name="policy"]', "exact")
    page.click("#run")
    page.wait_for_selector("#result:not([hidden])", timeout=120_000)
    moves = page.inner_text('#result-table tr[data-row="Moves per agent"] td')
    assert moves == ", ".join(f"{a} {n}" for a, n in expected["moves"].items())
    base = page.inner_text('#result-table tr[data-row="Base"] td')
    b = expected["base"]
    assert base == f"x {b['x_mm']:.3f} mm, y {b['y_mm']:.3f} mm, θ {b['theta_deg']:.3f} deg"
    page.frame_locator("#scene").locator("canvas").first.wait_for(timeout=60_000)
    assert page.problems == []


def test_a_bad_number_shows_its_error_beside_its_field(page, server) -> None:
    error = refused(page, server, "epsilon", "abc")
    assert error == "invalid epsilon: 'abc'; expected a number"


def _load_ur5(page) -> str:
    """Load example-robot-data's UR5 on the page by its path; the path."""
    urdf = str(third_party_path("ur5"))
    page.fill("#robot-path", urdf)
    page.dispatch_event("#robot-path", "change")
    page.wait_for_function(
        "() => document.querySelector('#robot-summary').textContent.startsWith('ur5: ')",
        timeout=60_000,
    )
    return urdf


def test_ur5_with_a_sampled_pose_reaches_it(page, server) -> None:
    urdf = _load_ur5(page)
    # The paper's tasks are RobuTER/ULM's: a UR5 starts from its own default start.
    assert page.input_value("#task") == ""
    page.click("#sample")
    page.wait_for_function(
        "() => document.querySelector('#solve-form [name=rpy]').value !== ''", timeout=30_000
    )
    target = page.input_value('#solve-form input[name="target"]')
    rpy = page.input_value('#solve-form input[name="rpy"]')
    assert len(target.split()) == 3 and len(rpy.split()) == 3
    page.select_option('select[name="policy"]', "exact")
    page.click("#run")
    page.wait_for_selector("#result:not([hidden])", timeout=120_000)
    expected = cli_json(
        "--robot", urdf, "--target", *target.split(), "--rpy", *rpy.split(),
        "--footsteps", "exact",
    )  # fmt: skip
    assert expected["status"] == "reached"
    status = page.inner_text('#result-table tr[data-row="Status"] td')
    assert status == "reached (target reached)"
    f_obj = page.inner_text('#result-table tr[data-row="f_Obj"] td')
    assert f_obj.endswith(f"→ {expected['f_obj_mm']:.3f} mm (ε 1 mm)")
    turned = page.inner_text('#result-table tr[data-row="Orientation error"] td')
    assert turned == (
        f"{expected['orientation_error_init_deg']:.3f} deg → "
        f"{expected['orientation_error_deg']:.3f} deg (ε 1 deg)"
    )
    assert expected["orientation_error_deg"] < 1.0 and expected["f_obj_mm"] < 1.0
    # Both errors plotted, one point each at the start and after each accepted move.
    lengths = {
        len(page.get_attribute(f"#fobj-plot polyline.{line}", "points").split())
        for line in ("fobj", "orientation")
    }
    if expected["restarts"] == 0:
        assert lengths == {expected["iterations"] + 1}
    else:  # the best attempt's moves alone
        (length,) = lengths
        assert 2 <= length <= expected["iterations"] + 1
    scene = page.frame_locator("#scene")
    scene.locator("canvas").first.wait_for(timeout=60_000)
    assert "orientation error" in scene.locator("#mmagents-banner").inner_text()
    assert page.problems == []


def _meshcat_commands(html: str) -> list[bytes]:
    """The commands a static meshcat page replays (msgpack, base64 in the page)."""
    import base64
    import re

    blobs = re.findall(r'"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [base64.b64decode(blob) for blob in blobs]


def _blind_midpoint(server) -> list[float]:
    """Where the effector passes midway along task 3's blind exact solve [mm]."""
    from mmagents import Robot, paper_task, solve

    robot, task = Robot.load("robuter_ulm"), paper_task(3)
    blind = solve(robot, task.target, task.configuration, task.base, footsteps="exact")
    return (robot.effector(blind.trajectory[len(blind.trajectory) // 2]) * 1000).tolist()


def _fill_box(page, name: str, size: str, position: str) -> None:
    page.click("#add-box")
    row = page.locator("#boxes .box").last
    row.locator('input[name="box_name"]').fill(name)
    row.locator('input[name="box_size"]').fill(size)
    row.locator('input[name="box_position"]').fill(position)


def test_a_box_added_on_the_page_is_kept_clear_of(page, server, tmp_path) -> None:
    """A box on task 3's blind path: the solve goes round it, as the CLI's with --scene."""
    centre = " ".join(f"{v:.1f}" for v in _blind_midpoint(server))
    (tmp_path / "box.toml").write_text(
        f'[[box]]\nname = "crate"\nsize = [150, 150, 150]\nposition = [{centre.replace(" ", ", ")}]\n'
        "rpy = [0, 0, 0]\n"
    )
    expected = cli_json(
        "--task", "3", "--footsteps", "exact", "--scene", str(tmp_path / "box.toml")
    )
    page.select_option('select[name="policy"]', "exact")
    _fill_box(page, "crate", "150 150 150", centre)
    with page.expect_request(lambda r: r.url.endswith("/api/solve")) as sent:
        page.click("#run")
    page.wait_for_selector("#result:not([hidden])", timeout=120_000)
    # The boxes go as a scene's tables, their numbers as JSON numbers; the footsteps as JSON.
    body = json.loads(sent.value.post_data)
    position = [float(v) for v in centre.split()]
    assert body["obstacles"] == {
        "box": [{"name": "crate", "size": [150, 150, 150], "position": position, "rpy": [0, 0, 0]}]
    }
    assert body["footsteps"] == {"policy": "exact"} and body["margin"] == 10
    status = page.inner_text('#result-table tr[data-row="Status"] td')
    assert status.startswith(expected["status"])
    clearance = page.inner_text('#result-table tr[data-row="Least clearance"] td')
    assert clearance.startswith(f"{expected['min_distance_mm']:.2f} mm")
    assert expected["min_distance_mm"] >= 10.0
    # The clearance chart: the start and every accepted move of the best attempt.
    page.wait_for_function("() => document.querySelector('#clearance').naturalWidth > 100")
    run = server.client.get("/api/runs").json()["runs"][-1]
    svg = server.client.get(f"/api/runs/{run}/clearance.svg").text
    points = svg.split('<polyline points="')[1].split('"')[0].split()
    history = server.client.get(f"/api/runs/{run}").json()["f_obj_history_mm"]
    assert len(points) == len(history) > 2 and "margin 10 mm" in svg
    # The animation draws the box and charts the clearance under it.
    assert page.get_attribute("#scene", "src") == f"/api/runs/{run}/animation.html"
    chart = page.frame_locator("#scene").locator("#mmagents-clearance svg")
    chart.wait_for(timeout=60_000)
    assert "margin 10 mm" in chart.get_attribute("aria-label")
    page.wait_for_timeout(500)
    assert page.problems == []


def test_a_start_in_a_box_is_refused_and_drawn_in_red(page, server) -> None:
    from mmagents import Robot, paper_task

    robot, task = Robot.load("robuter_ulm"), paper_task(3)
    start = robot.effector(robot.state(task.configuration, task.base)) * 1000
    runs_before = server.client.get("/api/runs").json()["runs"]
    _fill_box(page, "crate", "200 200 200", " ".join(f"{v:.1f}" for v in start))
    page.click("#run")
    error = page.locator('.error[data-form="solve"][data-field="start"]')
    error.wait_for(state="visible", timeout=30_000)
    assert error.inner_text().startswith("the start is in collision: ")
    assert "with box 'crate'" in error.inner_text()
    assert server.client.get("/api/runs").json()["runs"] == runs_before
    # The preview shows the start in its scene, the two bodies at fault in red.
    page.wait_for_function("() => document.querySelector('#scene').src.includes('obstacles')")
    preview = page.frame_locator("#scene")
    banner = preview.locator("#mmagents-banner")
    banner.wait_for(timeout=60_000)
    assert banner.inner_text().startswith("in collision: ") and "box 'crate'" in banner.inner_text()
    src = page.get_attribute("#scene", "src")
    drawn = [c for c in _meshcat_commands(server.client.get(src).text) if b"contact" in c]
    red = b"\xce\x00\xe0\x20\x20"  # msgpack's uint32 0xE02020, the contact's colour
    assert len(drawn) == 4 and sum(red in c for c in drawn) == 2  # 2 bodies, placed
    # A bad box is one line naming it and its field.
    page.locator('#boxes .box input[name="box_size"]').fill("200 -1 200")
    page.click("#run")
    scene_error = page.locator('.error[data-form="solve"][data-field="scene"]')
    scene_error.wait_for(state="visible", timeout=30_000)
    assert scene_error.inner_text() == (
        "invalid box 'crate': size: [200, -1, 200]; expected three lengths > 0 [mm] (x, y, z)"
    )
    assert not [p for p in page.problems if p.startswith("uncaught")]  # 400s are logged


def test_the_study_workers_field_starts_within_the_apps_cap(page, server) -> None:
    cap = server.client.get("/api/limits").json()["workers"]
    assert page.input_value('#study-form [name="workers"]') == str(min(2, cap))
    assert page.get_attribute('#study-form [name="workers"]', "title") == (
        f"1 to {cap} (this machine's cores)"
    )


def test_a_pose_weight_and_a_free_axis_go_as_json_and_solve_as_the_cli(page, server) -> None:
    """The pose fields the API has: the page sends them as JSON and answers as the CLI."""
    urdf = _load_ur5(page)
    page.fill('#solve-form input[name="target"]', "400, -200 500")
    page.fill('#solve-form input[name="rpy"]', "180 0 30")
    page.fill('#solve-form input[name="pose_weight"]', "250")
    page.select_option('#solve-form select[name="free_axis"]', "z")
    page.select_option('select[name="policy"]', "adaptive")
    page.fill('#solve-form input[name="steps"]', "2 4 3")
    with page.expect_response(lambda r: r.url.endswith("/api/solve")) as answered:
        page.click("#run")
    page.wait_for_selector("#result:not([hidden])", timeout=120_000)
    body = json.loads(answered.value.request.post_data)
    assert body == {
        "robot": urdf,
        "mobile_base": False,
        "target": [400, -200, 500],
        "rpy": [180, 0, 30],
        "footsteps": {"policy": "adaptive", "joint": 2, "translation": 4, "rotation": 3},
        "epsilon": 1,
        "epsilon_rot": 1,
        "max_iterations": 20000,
        "seed": 0,
        "pose_weight": 250,
        "free_axis": "z",
    }
    expected = cli_json(
        "--robot", urdf, "--target", "400", "-200", "500", "--rpy", "180", "0", "30",
        "--pose-weight", "250", "--free-axis", "z", "--footsteps", "adaptive", "2", "4", "3",
    )  # fmt: skip
    assert without_time(answered.value.json()) == without_time(expected)
    free = cli_json(
        "--robot", urdf, "--target", "400", "-200", "500", "--rpy", "180", "0", "30",
        "--footsteps", "adaptive", "2", "4", "3",
    )  # fmt: skip
    assert without_time(free) != without_time(expected)  # the two fields made a difference
    status = page.inner_text('#result-table tr[data-row="Status"] td')
    assert status.startswith(f"{expected['status']} (")
    turned = page.inner_text('#result-table tr[data-row="Orientation error"] td')
    assert turned.endswith(f"→ {expected['orientation_error_deg']:.3f} deg (ε 1 deg)")
    # Without an orientation, the pose weight is refused beside its field, as the CLI does.
    page.fill('#solve-form input[name="rpy"]', "")
    page.click("#run")
    error = page.locator('.error[data-form="solve"][data-field="pose_weight"]')
    error.wait_for(state="visible", timeout=30_000)
    assert error.inner_text().endswith("expected none without rpy or quat (a pose target)")
    assert not [p for p in page.problems if p.startswith("uncaught")]  # 400s are logged
