"""Scenes and collisions: the file format, its errors, and solves that never touch.

Every solve's path is checked here by a model of our own: Pinocchio's own URDF reading of
the collision meshes (not their convex hulls) and a coal box of the scene built here, on
the trajectory's states and on the straight motions between them, densely.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

from mmagents import InvalidInput, Robot, Scene, solve
from mmagents.robots import example_robot_data
from mmagents.runtimes import compiled
from mmagents.scene import motions as motions_module
from mmagents.scene.collisions import InCollision, World
from mmagents.scene.motions import CUT_M, DIP_M
from mmagents.scene.scene import WorldSpec
from tests.conftest import THIRD_PARTY, QueryCount, third_party_path

TABLE = {"size": [600, 600, 40], "position": [500, 0, -120], "name": "table"}


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_urdf(third_party_path("ur5"), ee_frame=THIRD_PARTY["ur5"][1])


def _table() -> Scene:
    scene = Scene()
    scene.add("box", **TABLE)
    return scene


def test_a_scene_file_in_mm_and_deg(tmp_path: Path) -> None:
    path = tmp_path / "room.toml"
    path.write_text(
        """
[[box]]
name = "table"
size = [500, 800, 40]
position = [450, 0, -100]
rpy = [0, 0, 90]
[[sphere]]
radius = 80
position = [300, 300, 200]
[[cylinder]]
radius = 60
length = 400
position = [0, 700, 200]
"""
    )
    scene = Scene.load(path)
    box, sphere, cylinder = scene.obstacles
    assert (box.label, sphere.label, cylinder.label) == (
        "box 'table'",
        "sphere 1",
        "cylinder 1",
    )
    assert box.dimensions == pytest.approx((0.5, 0.8, 0.04))
    np.testing.assert_allclose(box.placement.translation, [0.45, 0.0, -0.1])
    np.testing.assert_allclose(box.placement.rotation @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    assert sphere.dimensions == (0.08,) and cylinder.dimensions == pytest.approx((0.06, 0.4))


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("[[box]]\nsize = [1, 2]\nposition = [0, 0, 0]", "box 1: size"),
        ("[[box]]\nname = 'shelf'\nsize = [1, -2, 3]", "box 'shelf': size"),
        ("[[sphere]]\nradius = nan", "sphere 1: radius"),
        ("[[sphere]]\nradius = 5\nposition = [0, 'a', 0]", "sphere 1: position"),
        ("[[sphere]]\nradius = 5\ncolour = 'red'", "sphere 1: field"),
        ("[[cylinder]]\nradius = 5", "cylinder 1: length"),
        ("[[cone]]\nradius = 5", "'cone'; expected tables of box, sphere, cylinder"),
        (
            "[[box]]\nname = 'a'\nsize = [1, 1, 1]\n[[box]]\nname = 'a'\nsize = [1, 1, 1]",
            "box: name",
        ),
        ("[[box]\nsize = 1", "TOML"),
    ],
)
def test_a_bad_scene_is_one_line_naming_the_object_and_field(
    tmp_path: Path, text: str, words: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidInput) as raised:
        Scene.load(path)
    message = str(raised.value)
    assert words in message and "\n" not in message


def test_a_start_in_collision_is_refused_naming_the_two_bodies(ur5: Robot) -> None:
    scene = Scene()
    scene.add("box", size=[600, 600, 40], position=[500, 0, -60], name="table")
    with pytest.raises(InCollision) as raised:
        solve(ur5, (400, 100, 300), footsteps="exact", scene=scene)
    message = str(raised.value)
    assert message.startswith("the start is in collision: ")
    assert "with box 'table'" in message and "the margin is 10 mm" in message


def test_a_start_refused_once_is_refused_again_with_its_own_error(ur5: Robot) -> None:
    """The World remembers a start's check: the second solve from it raises as the first."""
    scene = Scene()
    scene.add("box", size=[600, 600, 40], position=[500, 0, -60], name="table")
    messages, errors = [], []
    for _ in range(2):
        with pytest.raises(InCollision) as raised:
            solve(ur5, (400, 100, 300), footsteps="exact", scene=scene)
        messages.append(str(raised.value))
        errors.append(raised.value)
    assert messages[0] == messages[1] and errors[0] is not errors[1]
    assert errors[1].distance_mm < 10.0 and errors[1].margin_mm == 10.0


def test_an_srdf_rewritten_between_solves_is_read_again(ur5: Robot, tmp_path: Path) -> None:
    """WorldSpec.of keeps a file's text while the file is the same; a new one is read anew."""
    path = tmp_path / "ur5.srdf"
    first = (
        '<robot name="ur5"><disable_collisions link1="base_link" link2="shoulder_link"/></robot>'
    )
    path.write_text(first)
    assert WorldSpec.of(Scene(), srdf=path).srdf == first
    second = first.replace("shoulder_link", "upper_arm_link") + "\n"
    path.write_text(second)
    assert WorldSpec.of(Scene(), srdf=path).srdf == second
    path.write_text("<robot")
    with pytest.raises(InvalidInput, match="srdf"):
        WorldSpec.of(Scene(), srdf=path)
    path.unlink()
    with pytest.raises(InvalidInput, match="srdf"):
        WorldSpec.of(Scene(), srdf=path)


class _Check:
    """An independent check: Pinocchio's reading of the collision meshes, a coal box."""

    def __init__(self, robot: Robot, scene: Scene) -> None:
        urdf = third_party_path("ur5")  # .../share/example-robot-data/robots/ur_description/...
        self.model = robot.model
        self.geometry = pin.buildGeomFromUrdf(
            robot.model, str(urdf), pin.COLLISION, package_dirs=[str(urdf.parents[4])]
        )
        robot_bodies = self.geometry.ngeoms
        for obstacle in scene:
            shape = coal.Box(*obstacle.dimensions)
            self.geometry.addGeometryObject(
                pin.GeometryObject(obstacle.name, 0, 0, obstacle.placement, shape)
            )
        for body in range(robot_bodies):
            for other in range(robot_bodies, self.geometry.ngeoms):
                self.geometry.addCollisionPair(pin.CollisionPair(body, other))
        self.data, self.geometry_data = self.model.createData(), self.geometry.createData()

    def distance(self, q: np.ndarray) -> float:
        pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, q)
        return min(r.min_distance for r in self.geometry_data.distanceResults)

    def path(self, robot: Robot, states) -> float:
        """The least distance to the scene along the path, every 0.25 deg of any joint."""
        qs = [robot.q(state) for state in states]
        least = self.distance(qs[0])
        for a, b in itertools.pairwise(qs):
            delta = pin.difference(self.model, a, b)
            steps = max(1, math.ceil(np.max(np.abs(delta)) / math.radians(0.25)))
            for k in range(1, steps + 1):
                least = min(least, self.distance(pin.integrate(self.model, a, delta * k / steps)))
        return least


def _targets(robot: Robot, world: World, n: int, seed: int) -> list[np.ndarray]:
    """FK-made targets of collision-free configurations."""
    rng = np.random.default_rng(seed)
    targets = []
    while len(targets) < n:
        state = robot.state(rng.uniform(-170, 170, size=6))
        if world.admits(robot.q(state)):
            targets.append(robot.effector(state) * 1000)
    return targets


def test_solves_over_a_table_never_come_within_the_margin(ur5: Robot) -> None:
    """Exact footsteps to FK-made targets over a table: every path keeps 10 mm from it by
    an independent check (within the checks' resolution), Solution.min_distance_mm is at
    least the margin, and the blind solves to the same targets do pass through it."""
    scene = _table()
    world, check = World.of(ur5, WorldSpec(scene)), _Check(ur5, scene)
    reached, blind_hits = 0, 0
    for target in _targets(ur5, world, 12, seed=5):
        aware = solve(ur5, target, footsteps="exact", scene=scene)
        assert aware.min_distance_mm is not None and aware.min_distance_mm >= 10.0
        assert check.path(ur5, aware.trajectory) >= 0.010 - DIP_M
        reached += aware.status.value == "reached"
        blind = solve(ur5, target, footsteps="exact")
        assert blind.min_distance_mm is None
        blind_hits += check.path(ur5, blind.trajectory) < 0.0
    assert reached >= 10
    assert blind_hits >= 1  # the scene changed what the agents did


def test_without_a_scene_nothing_is_checked(ur5: Robot) -> None:
    """No scene: the margin and self-collision settings change nothing, nothing is reported."""
    target = (350.0, 200.0, 400.0)
    plain = solve(ur5, target, footsteps="exact")
    other = solve(ur5, target, footsteps="exact", margin=50.0, self_collision=False)
    assert plain == other and plain.min_distance_mm is None
    assert "min_distance_mm" not in plain.summary()
    aware = solve(ur5, target, footsteps="exact", scene=_table())
    assert aware.summary()["min_distance_mm"] == aware.min_distance_mm >= 10.0


def test_self_collision_pairs_touching_at_the_start_are_listed_and_left_out() -> None:
    panda = Robot.from_urdf(third_party_path("panda"), ee_frame=THIRD_PARTY["panda"][1])
    world = World.of(panda, WorldSpec(Scene()))
    assert world.excluded  # the hand's fingers touch each other and the hand at the start
    assert all(" with " in pair for pair in world.excluded)
    start = panda.q(panda.neutral_state())
    assert world.admits(start) and world.clearance(start)[0] == math.inf
    solution = solve(panda, (400, 200, 500), footsteps="exact", scene=Scene())
    assert solution.min_distance_mm is None and solution.status.value == "reached"


@pytest.mark.parametrize("margin", [-1.0, math.nan, math.inf, "10", True])
def test_a_bad_margin_is_refused_naming_it(ur5: Robot, margin: object) -> None:
    with pytest.raises(InvalidInput) as raised:
        solve(ur5, (350, 200, 400), scene=_table(), margin=margin)  # type: ignore[arg-type]
    assert raised.value.field == "margin" and "[mm]" in str(raised.value)


def test_the_cli_with_a_scene_file(tmp_path: Path) -> None:
    """``solve-target --scene`` as a real subprocess: the clearance in the JSON, and a start
    in collision or a bad file as one line and exit 2."""
    import json

    from tests.conftest import run_cli

    urdf = str(third_party_path("ur5"))
    common = ["solve-target", "--robot", urdf, "--ee-frame", "tool0", "--footsteps", "exact"]
    room = tmp_path / "room.toml"
    room.write_text("[[box]]\nname = 'table'\nsize = [600, 600, 40]\nposition = [500, 0, -120]\n")
    page = tmp_path / "solve.html"
    done = run_cli(
        *common,
        "--target",
        "400",
        "100",
        "200",
        "--scene",
        str(room),
        "--json",
        "--html",
        str(page),
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["status"] == "reached" and summary["min_distance_mm"] >= 10.0
    # The exported animation charts the clearance: its least value is the JSON's.
    chart = page.read_text().split('<div id="mmagents-clearance"')[1]
    assert f"least {summary['min_distance_mm']:.1f} mm, margin 10 mm" in chart
    room.write_text("[[box]]\nname = 'table'\nsize = [600, 600, 40]\nposition = [500, 0, -60]\n")
    hit = run_cli(*common, "--target", "400", "100", "200", "--scene", str(room))
    assert hit.returncode == 2 and "Traceback" not in hit.stderr
    (line,) = hit.stderr.strip().splitlines()
    assert line.startswith("error: the start is in collision: ") and "box 'table'" in line
    room.write_text("[[box]]\nsize = [600, -1, 40]\n")
    bad = run_cli(*common, "--target", "400", "100", "200", "--scene", str(room))
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        f"error: invalid {room}: box 1: size: [600, -1, 40]; "
        "expected three lengths > 0 [mm] (x, y, z)"
    ]


def test_a_base_that_would_drive_through_a_table_leg_stops_short(robuter: Robot) -> None:
    """RobuTER/ULM's target lies beyond a table leg right in front of the base: the blind
    solve drives through the leg; with the leg in the scene the base drives up to it and
    stops at the margin, and no state of the path nor motion between comes within the
    margin (by Pinocchio's own reading of our URDF's collision shapes and a coal box)."""
    leg = Scene()
    leg.add("box", size=[60, 60, 700], position=[1500, 0, 350], name="table leg")
    start, target = robuter.neutral_state(), (3000.0, 0.0, 900.0)
    blind = solve(robuter, target, footsteps="exact")
    aware = solve(robuter, target, footsteps="exact", scene=leg)
    model = robuter.model
    geometry = pin.buildGeomFromUrdf(model, str(robuter.urdf_path), pin.COLLISION)
    bodies = geometry.ngeoms
    (obstacle,) = leg.obstacles
    geometry.addGeometryObject(
        pin.GeometryObject("leg", 0, 0, obstacle.placement, coal.Box(*obstacle.dimensions))
    )
    for body in range(bodies):
        geometry.addCollisionPair(pin.CollisionPair(body, bodies))
    data, geometry_data = model.createData(), geometry.createData()

    def least(states) -> float:
        qs = [robuter.q(s) for s in (start, *states)]
        found = math.inf
        for a, b in itertools.pairwise(qs):
            delta = pin.difference(model, a, b)
            steps = max(1, math.ceil(np.max(np.abs(delta)) / 0.002))  # 2 mm, 0.1 deg
            for k in range(steps + 1):
                q = pin.integrate(model, a, delta * k / steps)
                pin.computeDistances(model, data, geometry, geometry_data, q)
                found = min(found, min(r.min_distance for r in geometry_data.distanceResults))
        return found

    assert least(blind.trajectory) < 0.0  # the blind base drives through the leg
    # With the leg: the base drives up to it and stops at the margin (within 0.1 mm), its
    # exact drive cut short there.
    assert aware.min_distance_mm is not None
    assert 10.0 <= aware.min_distance_mm <= 10.0 + CUT_M * 1000
    assert aware.base is not None and aware.base[0] > 800.0
    assert least(aware.trajectory) >= 0.010 - DIP_M


def test_an_exact_move_into_a_ball_is_cut_at_the_margin(ur5: Robot) -> None:
    """The elbow's exact move to its unconstrained minimum (-120 deg) would swing the forearm
    through a ball placed where the forearm passes at -60 deg: the agent proposes the move
    cut where the forearm is the margin from the ball (within 0.1 mm), and without the scene
    the whole move."""
    from mmagents import Footsteps
    from mmagents.agents.protocol import Inform
    from mmagents.agents.team import TeamPlan, spawn
    from mmagents.robot.kinematics import Kinematics

    elbow = ur5.joint_names.index("elbow_joint")
    start, goal = ur5.state([0, -90, 0, 0, 0, 0]), ur5.state([0, -90, -120, 0, 0, 0])
    data = ur5.model.createData()
    pin.forwardKinematics(ur5.model, data, ur5.q(ur5.state([0, -90, -60, 0, 0, 0])))
    ends = [data.oMi[ur5.model.getJointId(n)].translation for n in ("elbow_joint", "wrist_1_joint")]
    scene = Scene()
    scene.add("sphere", radius=40, position=list((ends[0] + ends[1]) * 500), name="ball")
    world = World.of(ur5, WorldSpec(scene))
    assert world.admits(ur5.q(start)) and world.admits(ur5.q(goal))  # both ends are clear
    (agent,) = spawn(ur5, TeamPlan.of(ur5, only={"elbow_joint"}), Footsteps(policy="exact")).agents
    q = ur5.q(start)
    q.flags.writeable = False
    target = tuple(ur5.effector(goal))
    snapshot = Kinematics(ur5).snapshot(q)
    inform = Inform(start, snapshot.cost(target), q, snapshot)
    free = agent.decide(inform, target)
    assert free is not None and math.degrees(free.state.joints[elbow]) == pytest.approx(-120)
    agent.world = world
    cut = agent.decide(inform, target)
    assert cut is not None and -60 < math.degrees(cut.state.joints[elbow]) < 0
    clearance, pair = world.clearance(ur5.q(cut.state))
    assert pair == "forearm_link with sphere 'ball'"
    assert 0.010 <= clearance <= 0.010 + CUT_M
    assert cut.f_obj < inform.f_obj


def test_a_base_turning_past_a_ball_is_stopped_before_its_margin_wherever_checks_fall(
    robuter: Robot,
) -> None:
    """RobuTER's base turns in place past a 2 mm ball by its corner, whose path cuts 1.5 mm
    into the ball's 2 mm margin over less than 10 mm of the corner's travel. From each of 25
    starts 0.04 deg apart (so the checks' points slide along the path), the motion check
    stops the turn before the ball, and nowhere on what it admits (the clearance sampled every
    0.005 deg) does the base come more than ``DIP_M`` within the margin; the compiled core's
    check stops each where the Python one does. (Checks every 10 mm of travel near the
    margin, as before, let every one of these turns through.)"""
    margin = 0.002
    plain = World.of(robuter, WorldSpec.of(Scene(), margin=margin))
    neutral = robuter.neutral_state()

    def turned(degrees: float) -> np.ndarray:
        return robuter.q(neutral._replace(base=(0.0, 0.0, math.radians(degrees))))

    box, placement = plain.placed(0, turned(0.0))
    assert plain.geometry.geometryObjects[0].name == "base_link_0"
    half = np.array(box.halfSide)
    corners = [
        placement[:3, :3] @ (half * (sx, sy, 0.0)) + placement[:3, 3]
        for sx in (-1, 1)
        for sy in (-1, 1)
    ]
    corner = max(corners, key=lambda p: math.hypot(p[0], p[1]))  # the one turning widest
    radius = math.hypot(corner[0], corner[1])
    out = np.array([corner[0], corner[1], 0.0]) / radius
    scene = Scene()
    scene.add("sphere", radius=2, position=((corner + out * 0.0025) * 1000).tolist(), name="ball")
    world = World.of(robuter, WorldSpec.of(scene, margin=margin))
    near = np.arange(-3.0, 3.0, 0.005)
    profile = np.array([world.clearance(turned(d))[0] - margin for d in near])
    inside = near[profile < 0.0]
    assert profile.min() < -0.001  # the corner's path cuts over 1 mm into the margin
    assert 0.0 < math.radians(inside[-1] - inside[0]) * radius < 0.010  # of its travel [m]
    end = turned(20.0)
    twin = compiled._CORE and compiled._CORE.World(world.model, world.geometry, world.tables())
    for first in np.arange(-20.0, -19.0, 0.04):
        reach = world.reach(turned(first), end)
        assert not twin or twin.reach(turned(first), end) == reach  # the core's, to the bit
        last = first + reach * (20.0 - first)
        assert last < inside[0]  # stopped before the ball
        admitted = profile[(near >= first) & (near <= last)]
        assert admitted.min(initial=math.inf) >= -DIP_M - 1e-12


def test_panda_folding_its_hand_onto_its_shoulder_is_refused() -> None:
    """With Panda's SRDF (example-robot-data's): a start with the hand folded onto
    panda_link1 is refused naming the two links; solves to the places such folds put the
    hand never pass through self-contact by an independent check (Pinocchio's own reading of
    the meshes, every pair the SRDF does not disable), where blind solves do."""
    panda = Robot.from_urdf(third_party_path("panda"), ee_frame=THIRD_PARTY["panda"][1])
    urdf = third_party_path("panda")
    srdf = urdf.parents[1] / "srdf" / "panda.srdf"
    folds = [
        [-77.8, -62.1, -44.0, -169.2, -20.5, 7.2, -84.8],
        [127.3, -73.4, -52.1, -169.2, -26.4, 19.6, 22.6],
        [164.6, -90.4, -108.9, -168.9, 10.5, 45.1, -150.3],
    ]
    with pytest.raises(InCollision) as raised:
        solve(panda, (400, 0, 400), folds[0], footsteps="exact", scene=Scene(), srdf=srdf)
    assert raised.value.pair in ("panda_link1 with panda_hand", "panda_hand with panda_link1")
    model = panda.model
    geometry = pin.buildGeomFromUrdf(
        model, str(urdf), pin.COLLISION, package_dirs=[str(urdf.parents[4])]
    )
    geometry.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geometry, str(srdf))
    data, geometry_data = model.createData(), geometry.createData()

    def touches(states) -> bool:
        qs = [panda.q(s) for s in (panda.neutral_state(), *states)]
        for a, b in itertools.pairwise(qs):
            delta = pin.difference(model, a, b)
            steps = max(1, math.ceil(np.max(np.abs(delta)) / math.radians(0.5)))
            for k in range(steps + 1):
                q = pin.integrate(model, a, delta * k / steps)
                if pin.computeCollisions(model, data, geometry, geometry_data, q, True):
                    return True
        return False

    blind_touches = 0
    for fold in folds:
        target = panda.effector(panda.state(fold)) * 1000
        aware = solve(panda, target, footsteps="exact", scene=Scene(), srdf=srdf)
        assert not touches(aware.trajectory)
        blind_touches += touches(solve(panda, target, footsteps="exact").trajectory)
    assert blind_touches >= 1


def test_a_missing_srdf_is_refused_naming_it(ur5: Robot, tmp_path: Path) -> None:
    with pytest.raises(InvalidInput) as raised:
        solve(ur5, (350, 200, 400), scene=_table(), srdf=tmp_path / "none.srdf")
    assert raised.value.field == "srdf" and "none.srdf" in str(raised.value)


def test_agents_on_threads_keep_to_the_scene_as_in_one_thread(ur5: Robot) -> None:
    """A thread per agent (a round timeout) shares one World: the same Solution.

    The clearance to rounding only: coal starts each distance from the last one's witness
    (the order of the agents' checks differs), which moves its last bits.
    """
    scene = _table()
    target = (400.0, 100.0, 200.0)
    direct = solve(ur5, target, footsteps="exact", scene=scene)
    threaded = solve(ur5, target, footsteps="exact", scene=scene, round_timeout=30)
    assert threaded.trajectory == direct.trajectory
    assert threaded.min_distance_mm == pytest.approx(direct.min_distance_mm, abs=1e-9)


def test_a_hostile_scene_file_is_refused_without_reading_it(tmp_path: Path) -> None:
    """A device, a folder, an oversized file or too many objects: one line each, never read
    for ever nor built."""
    from mmagents.scene.scene import MAX_OBSTACLES, MAX_SCENE_BYTES

    for where in ("/dev/zero", str(tmp_path)):
        with pytest.raises(InvalidInput, match="a regular TOML file"):
            Scene.load(where)
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * MAX_SCENE_BYTES)
    with pytest.raises(InvalidInput, match=f"at most {MAX_SCENE_BYTES} bytes"):
        Scene.load(big)
    many = tmp_path / "many.toml"
    many.write_text("[[sphere]]\nradius = 1\n" * (MAX_OBSTACLES + 1))
    with pytest.raises(InvalidInput, match=f"at most {MAX_OBSTACLES} objects"):
        Scene.load(many)


def test_a_solver_sees_obstacles_added_to_its_scene_since_the_last_solve(ur5: Robot) -> None:
    """The Solver keeps its collision model between solves; a box added to the same Scene
    object since is in the next solve's (here: right where the start's wrist is)."""
    from mmagents import Solver, SolveSpec

    scene = _table()
    target = (400.0, 100.0, 200.0)
    with Solver(ur5, footsteps="exact") as solver:
        spec = SolveSpec.from_user_units(ur5, target, scene=scene)
        assert solver.solve(spec).min_distance_mm >= 10.0
        scene.add("box", size=[600, 600, 40], position=[500, 0, -60], name="low shelf")
        with pytest.raises(InCollision, match="box 'low shelf'"):
            solver.solve(SolveSpec.from_user_units(ur5, target, scene=scene))
        with pytest.raises(InCollision, match="box 'low shelf'"):  # the spec holds the Scene
            solver.solve(spec)


def _ur5_world(ur5: Robot) -> World:
    """UR5 over the table with its self-collision pairs (the SRDF's exclusions)."""
    srdf = str(example_robot_data("ur_description/srdf/ur5.srdf"))
    return World.of(ur5, WorldSpec.of(_table(), 0.01, True, srdf))


def _admitted_q(robot: Robot, world: World, rng: np.random.Generator) -> np.ndarray:
    while True:
        q = robot.q(robot.state(rng.uniform(-170, 170, size=len(robot.joints))))
        if world.admits(q):
            return q


def _fresh_slack(world: World, q: np.ndarray) -> np.ndarray:
    """Every pair's slack at ``q`` measured anew [m]: all pairs queried, none kept."""
    return world._distances(world.data, q) - world._required


@pytest.mark.parametrize("joint", range(6))
def test_a_start_keeps_the_measured_slack_of_the_pairs_its_move_leaves_in_place(
    ur5: Robot, joint: int
) -> None:
    """After one joint's move, the pairs whose two bodies are placed as before (to the
    bit, by Pinocchio's placements) keep the slack measured at the last state, equal to a
    new measurement; every other pair starts from its spheres' bound, below its slack."""
    world = _ur5_world(ur5)
    rng = np.random.default_rng(joint)
    q = _admitted_q(ur5, world, rng)
    last = world._start(q)
    world._measure(last, world._all_pairs)  # every pair measured at q
    placed = [m.homogeneous.copy() for m in world.data.oMg]  # as _measure placed them at q
    moved = q.copy()
    moved[ur5.joints[joint].idx_q] += 0.3
    fresh = _fresh_slack(world, moved)
    same = [np.array_equal(m.homogeneous, p) for m, p in zip(world.data.oMg, placed, strict=True)]
    pairs = world.geometry.collisionPairs
    unmoved = np.array([same[p.first] and same[p.second] for p in pairs])
    start = world._start(moved)
    assert start.exact.tolist() == unmoved.tolist()
    assert unmoved.any() or joint == 0  # the first joint moves every body but the base
    np.testing.assert_array_equal(start.slack[unmoved], fresh[unmoved])
    assert (start.slack[~unmoved] <= fresh[~unmoved] + 1e-12).all()


def test_a_moved_base_keeps_nothing_measured(robuter: Robot) -> None:
    """A base's move places every body anew: no pair keeps the last state's slack."""
    scene = Scene()
    scene.add("box", name="wall", size=[4000, 100, 2500], position=[0, -1500, 1250])
    world = World.of(robuter, WorldSpec.of(scene, 0.01, False, None))
    q = robuter.q(robuter.neutral_state())
    world._measure(world._start(q), world._all_pairs)
    moved = q.copy()
    assert robuter.base is not None
    moved[robuter.base.idx_q] += 0.01
    assert not world._start(moved).exact.any()


def test_a_motion_check_skips_the_pairs_its_spheres_carry_and_reaches_as_far(
    ur5: Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Conservative advancement takes a pair's spheres' bound, unmeasured, where it carries
    the pair past the motion's end: on 150 random one-joint motions every reach is the
    same as when every due pair is measured, with fewer distance queries."""
    world = _ur5_world(ur5)
    rng = np.random.default_rng(5)
    motions = []
    for _ in range(150):
        q = _admitted_q(ur5, world, rng)
        moved = q.copy()
        moved[ur5.joints[int(rng.integers(6))].idx_q] += rng.normal(0.0, 1.0)
        motions.append((q, moved))
    count = QueryCount(monkeypatch)

    def reaches() -> tuple[list[float], int]:
        world._starts.clear()
        count.queries = 0
        return [world._reach(q, moved) for q, moved in motions], count.queries

    skipping, with_skips = reaches()
    monkeypatch.setattr(motions_module, "_carried", lambda *_: False)
    measuring, without = reaches()
    assert skipping == measuring
    assert 0.0 < min(skipping) < 1.0 and max(skipping) == 1.0  # cut short and whole both
    assert with_skips < without


@pytest.mark.parametrize(
    ("slack", "most"),
    [
        (lambda t: 0.02 - 0.05 * t, 2),  # a straight approach
        (lambda t: 0.01 * math.cos(3.0 * t) - 0.002, 3),  # a curved one
        (lambda t: max(0.0, 0.004 - 0.02 * t) - max(0.0, t - 0.6), None),  # touching
    ],
)
def test_a_motion_cut_short_ends_clear_within_cut_m_of_where_it_would_not(slack, most) -> None:
    """A motion whose one pair's slack crosses zero (as measured: a pair touching, slack 0,
    does not hold) is cut at a point where the slack is above zero and within ``CUT_M``
    of travel of one where it is not. Where the slack comes down near linearly the cut
    takes two or three probes, where halving the interval between the last two checks
    would take from 4 to 8; a touch (no slope to follow) takes no more than halving."""
    fastest = 0.05  # [m per unit of motion]
    probes: list[float] = []  # the cut's
    checks: list[float] = []  # the advancement's own (they pass `carried`)

    def slack_at(t: float, which: list[int], carried: object) -> list[motions_module.Found]:
        (probes if carried is None else checks).append(t)
        return [motions_module.slack_only(slack(t)) for _ in which]

    first = [motions_module.slack_only(slack(0.0))]
    reach = motions_module.advance(slack_at, first, [fastest])
    grid = np.linspace(0.0, 1.0, 100_001)
    broken = grid[np.array([slack(t) for t in grid]) <= 0.0]
    assert 0.0 < reach < broken[0] and slack(reach) > 0.0
    assert (broken[0] - reach) * fastest <= CUT_M + 1e-12
    held = max([0.0, *(t for t in checks if slack(t) > 0.0)])
    crossed = min(t for t in checks if slack(t) <= 0.0)
    halvings = math.ceil(math.log2((crossed - held) * fastest / CUT_M))
    assert 0 < len(probes) <= (halvings if most is None else most)
    assert most is None or halvings >= 4
