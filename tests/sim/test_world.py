"""The pymunk world on the real engine: pushing, friction, walls, determinism, sensors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfdc.angles import wrap_angle
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import CirclePath, LeaderPath, ObjectSpec, RobotSpec, Scene
from lfdc.sim.world import World


def _scene(robots: list[RobotSpec], objects: list[ObjectSpec] | None = None) -> Scene:
    return Scene(robots=robots, objects=objects or [])


def test_api_shapes_and_accel_limit() -> None:
    w = World(_scene([RobotSpec(id=3, x=0.2, y=0.3), RobotSpec(id=5, x=0.5, y=0.3, theta=1.0)]))
    assert w.dt == pytest.approx(1 / 60) and w.robot_ids == [3, 5]
    assert w.robot_poses().shape == (2, 3) and w.robot_velocities().shape == (2, 2)
    w.set_wheel_speeds(np.array([[1.0, 1.0], [-0.05, 0.05]]))  # 1 m/s is clipped to 0.15
    w.step()
    assert w.wheel_speeds()[0] == pytest.approx([1.0 / 60, 1.0 / 60])  # 1 m/s^2 * dt
    w.step(59)
    assert w.time_s == pytest.approx(1.0)
    assert w.wheel_speeds()[0] == pytest.approx([0.15, 0.15])
    v, om = w.robot_velocities().T
    assert v[0] == pytest.approx(0.15, rel=0.05) and om[1] == pytest.approx(0.1 / 0.03, rel=0.05)
    assert w.robot_poses()[0, 0] > 0.2 + 0.1


def test_robot_pushes_box_and_free_box_stays() -> None:
    scene = _scene(
        [RobotSpec(id=0, x=0.15, y=0.30)],
        [
            ObjectSpec(id="pushed", colour="red", size_m=0.06, x=0.24, y=0.30),
            ObjectSpec(id="free", colour="blue", size_m=0.06, x=0.40, y=0.50),
        ],
    )
    w = World(scene)
    w.set_wheel_speeds(np.array([[0.08, 0.08]]))
    w.step(60)
    assert frozenset(("robot:0", "pushed")) in w.contacts()
    w.step(120)
    poses = w.object_poses()
    assert poses["pushed"][0] > 0.24 + 0.1
    assert poses["free"] == pytest.approx([0.40, 0.50, 0.0], abs=1e-12)
    assert np.abs(w.object_velocities()["free"]).max() < 1e-12
    w.set_wheel_speeds(np.zeros((1, 2)))
    w.step(60)  # ground friction stops the box once the robot stops
    assert np.hypot(*w.object_velocities()["pushed"][:2]) < 1e-3


def test_heavy_box_resists_one_robot() -> None:
    w = World(
        _scene(
            [RobotSpec(id=0, x=0.15, y=0.30)],
            [ObjectSpec(id="b", colour="red", size_m=0.06, mass_kg=2.0, x=0.21, y=0.30)],
        )
    )
    w.set_wheel_speeds(np.array([[0.15, 0.15]]))
    w.step(120)  # mu m g = 7.8 N > the 1.2 N the wheels can give
    assert w.object_poses()["b"][0] == pytest.approx(0.21, abs=1e-3)


def test_nothing_passes_through_walls() -> None:
    scene = generate_scene("colour_sorting", 2, robots=6)
    w = World(scene)
    rng = np.random.default_rng(0)
    half = 0.02
    for _ in range(60):  # 20 s of random full-speed driving, mostly straight
        w.set_wheel_speeds(
            np.where(rng.random((6, 1)) < 0.7, 0.15, rng.uniform(-0.15, 0.15, (6, 2)))
        )
        w.step(20)
        p = w.robot_poses()
        assert np.all(p[:, 0] > half * 0.9) and np.all(p[:, 0] < 0.8 - half * 0.9)
        assert np.all(p[:, 1] > half * 0.9) and np.all(p[:, 1] < 0.6 - half * 0.9)
        for oid, o in w.object_poses().items():
            assert 0 < o[0] < 0.8 and 0 < o[1] < 0.6, oid


def test_box_pushed_into_wall_stays_inside() -> None:
    w = World(
        _scene(
            [RobotSpec(id=0, x=0.60, y=0.30)],
            [ObjectSpec(id="b", colour="red", size_m=0.06, x=0.66, y=0.30)],
        )
    )
    w.set_wheel_speeds(np.array([[0.15, 0.15]]))
    w.step(600)
    assert w.object_poses()["b"][0] <= 0.8 - 0.03 + 1e-3
    assert w.robot_poses()[0, 0] <= 0.8 - 0.06 - 0.02 + 2e-3
    assert frozenset(("b", "wall")) in w.contacts()


def test_same_seed_same_trajectory_to_the_bit() -> None:
    def run() -> np.ndarray:
        w = World(generate_scene("object_transport", 5))
        rng = np.random.default_rng(1)
        out = []
        for _ in range(50):
            w.set_wheel_speeds(rng.uniform(-0.15, 0.15, (2, 2)))
            w.step(6)
            out.append(np.concatenate([w.robot_poses().ravel(), *w.object_poses().values()]))
        return np.array(out)

    a, b = run(), run()
    assert a.tobytes() == b.tobytes()


def test_proximity_sees_box_ahead() -> None:
    w = World(
        _scene(
            [RobotSpec(id=0, x=0.20, y=0.30), RobotSpec(id=1, x=0.2, y=0.1, theta=math.pi / 2)],
            [ObjectSpec(id="b", colour="red", size_m=0.06, x=0.30, y=0.30)],
        )
    )
    r = w.proximity()
    assert r[0] == pytest.approx(0.30 - 0.03 - 0.20 - 0.02, abs=1e-3)
    assert r[1] == pytest.approx(0.10)  # nothing within range: clipped at max


def test_leader_follows_path_and_intruder_appears() -> None:
    path = LeaderPath(waypoints=[(0.2, 0.3), (0.6, 0.3), (0.6, 0.5)], speed_mps=0.05, start_s=1.0)
    scene = _scene(
        [],
        [
            ObjectSpec(
                id="lead",
                kind="leader",
                colour="green",
                shape="cylinder",
                size_m=0.05,
                x=0.2,
                y=0.3,
                path=path,
            ),
            ObjectSpec(
                id="intr", kind="intruder", colour="red", size_m=0.05, x=0.4, y=0.1, appear_s=2.0
            ),
        ],
    )
    w = World(scene)
    w.step(60)
    assert not w.object_visible()["intr"] and "intr" not in {n for p in w.contacts() for n in p}
    assert not w.state().object_visible[1]
    w.step(120)  # t = 3 s
    assert w.object_visible()["intr"]
    assert w.object_poses()["lead"][:2] == pytest.approx([0.3, 0.3], abs=1e-6)
    w.step(60 * 9)  # t = 12 s: 0.55 m along the path
    x, y, th = w.object_poses()["lead"]
    assert (x, y) == pytest.approx((0.6, 0.45), abs=1e-6)
    assert wrap_angle(th - math.pi / 2) == pytest.approx(0.0, abs=1e-3)


def test_leader_on_a_parametric_circle() -> None:
    path = LeaderPath(
        circle=CirclePath(cx=0.4, cy=0.3, radius_m=0.15, start_rad=-math.pi / 2), speed_mps=0.05
    )
    leader = ObjectSpec(
        id="lead",
        kind="leader",
        colour="green",
        shape="cylinder",
        size_m=0.05,
        x=0.4,
        y=0.15,
        path=path,
    )
    w = World(_scene([], [leader]))
    w.step(60 * 4)  # 0.2 m of arc = 1.333 rad
    x, y, _ = w.object_poses()["lead"]
    assert math.hypot(x - 0.4, y - 0.3) == pytest.approx(0.15, abs=1e-3)
    assert math.atan2(y - 0.3, x - 0.4) == pytest.approx(-math.pi / 2 + 0.2 / 0.15, abs=0.01)
    with pytest.raises(ValueError, match="exactly one"):
        LeaderPath(waypoints=[(0.1, 0.1), (0.2, 0.2)], circle=path.circle)
