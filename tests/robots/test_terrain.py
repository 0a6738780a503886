import math

import numpy as np
import pytest

from robots.terrain import TERRAINS, Terrain, make_terrain, slope, transition


def _surface_z(client, x):
    hit = client.rayTest([x, 0.0, 10.0], [x, 0.0, -10.0])[0]
    assert hit[0] >= 0, f"no ground under x={x}"
    return hit[3][2]


@pytest.mark.parametrize(
    "name,deg", [("up10", 10.0), ("down10", -10.0), ("flat", 0.0), ("up7.5", 7.5)]
)
def test_built_slope_has_the_requested_angle(client, name, deg):
    terrain = make_terrain(name)
    terrain.build(client)
    z0, z1 = _surface_z(client, 0.5), _surface_z(client, 2.5)
    assert math.degrees(math.atan2(z1 - z0, 2.0)) == pytest.approx(deg, abs=1e-3)
    assert terrain.height(1.0) == pytest.approx(_surface_z(client, 1.0), abs=1e-6)
    assert math.degrees(terrain.slope_rad(1.0)) == pytest.approx(deg)


@pytest.mark.parametrize(
    "name", ["flat_to_up10", "down10_to_flat", "up10_to_flat", "flat_to_down10"]
)
def test_transitions_have_no_step_and_start_level_with_the_robot(client, name):
    terrain = make_terrain(name)
    terrain.build(client)
    kink = terrain.vertices()[1, 0]
    assert terrain.arc_length(0.0, kink) == pytest.approx(0.5)  # 0.5 m ahead along the surface
    xs = np.linspace(kink - 0.0525, kink + 0.0475, 21)  # not exactly on the corner edge
    zs = np.array([_surface_z(client, x) for x in xs])
    expected = np.array([terrain.height(x) for x in xs])
    np.testing.assert_allclose(
        zs, expected, atol=5e-4
    )  # < 0.5 mm: ray-test precision at the corner
    assert _surface_z(client, 0.0) == pytest.approx(0.0, abs=1e-9)


def test_a_tilted_terrain_raises_every_segment_and_keeps_its_friction(client):
    base = transition(-10.0, 0.0, friction=0.7)
    up = base.tilted(2.0)
    assert [s for _, s in up.segments] == [-8.0, 2.0] and up.friction == 0.7
    assert [length for length, _ in up.segments] == [length for length, _ in base.segments]
    assert up.name == "down10_to_flat+2deg" and base.tilted(-2.0).name == "down10_to_flat-2deg"
    flat_up = make_terrain("flat").tilted(2.0)
    flat_up.build(client)
    z0, z1 = _surface_z(client, 0.5), _surface_z(client, 2.5)
    assert math.degrees(math.atan2(z1 - z0, 2.0)) == pytest.approx(2.0, abs=1e-3)
    with pytest.raises(ValueError, match="tilt.*50"):
        base.tilted(50.0)
    with pytest.raises(ValueError, match="slope"):
        slope(40.0).tilted(10.0)


def test_arc_length_is_along_the_surface():
    t = slope(10.0)
    assert t.arc_length(0.0, 1.0) == pytest.approx(1.0 / math.cos(math.radians(10)))
    assert t.arc_length(1.0, 0.0) == pytest.approx(-1.0 / math.cos(math.radians(10)))
    tr = transition(0.0, 10.0, at_m=0.5)
    assert tr.arc_length(0.0, 1.5) == pytest.approx(0.5 + 1.0 / math.cos(math.radians(10)))
    assert TERRAINS["flat"].arc_length(-0.3, 1.2) == pytest.approx(1.5)


def test_friction_is_set_on_the_ground(client):
    ids = make_terrain("flat").build(client, friction=0.42)
    assert client.getDynamicsInfo(ids[0], -1)[1] == pytest.approx(0.42)


@pytest.mark.parametrize("bad", ["moon", "up", "flat_to_", 3])
def test_unknown_terrain_names_the_valid_choices(bad):
    with pytest.raises(ValueError, match="valid") as err:
        make_terrain(bad)
    assert "flat_to_up10" in str(err.value) and repr(bad) in str(err.value)


def test_too_steep_a_pattern_names_the_value():
    with pytest.raises(ValueError, match="50"):
        make_terrain("up50")


def test_terrain_dataclass_validates_its_fields():
    with pytest.raises(ValueError, match="slope"):
        Terrain("steep", ((5.0, 60.0),))
    with pytest.raises(ValueError, match="friction"):
        Terrain("ice", ((5.0, 0.0),), friction=0.0)
    with pytest.raises(ValueError, match="length"):
        Terrain("short", ((0.0, 0.0),))


def test_a_bool_is_not_a_number_in_robot_specs():
    from robots.base import MotorSpec

    with pytest.raises(
        ValueError, match=r"MotorSpec.gear_ratio=True: expected a finite number > 0"
    ):
        MotorSpec(1.0, 0.1, True)
