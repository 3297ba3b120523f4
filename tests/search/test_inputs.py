"""Bad simulation input gets a clear error naming it, early (a bad argument an OptionError, a start
that is not free a WorldError), and leaves the house as it was."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.search import run_trial
from chainsearch.world import generate_house

HOUSE = generate_house(0, seed=1)
GOOD = dict(target="toothbrush", start=(3.0, 6.0, 0.0), method="random", seed=3, time_limit=8.0)

not_finite = st.sampled_from([math.nan, math.inf, -math.inf])
not_a_number = st.sampled_from(["1", None, True, [1.0], object()])


def bad_starts():
    xmin, ymin, xmax, ymax = HOUSE.bounds()
    furniture = [o for o in HOUSE.objects if o.kind == "furniture" and o.size[0] > 0.8]
    outside = st.tuples(st.one_of(st.floats(-50, xmin - 0.5), st.floats(xmax + 0.5, 50)), st.floats(ymin, ymax),
                        st.just(0.0))
    nan = st.tuples(not_finite, st.just(4.0), st.just(0.0)) | st.tuples(st.just(3.0), st.just(4.0), not_finite)
    inside = st.sampled_from([(o.x, o.y, 0.0) for o in furniture])  # the middle of a bed, a sofa, ...
    shape = st.sampled_from([(1.0, 2.0), (1.0, 2.0, 3.0, 4.0), "here", 5.0])
    return outside | nan | inside | shape


def result(r):
    return r.found, r.time_s, r.path_length_m, r.path


BEFORE = result(run_trial(HOUSE, **GOOD))


def check_still_valid():
    assert result(run_trial(HOUSE, **GOOD)) == BEFORE


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(start=bad_starts())
def test_a_start_outside_the_rooms_not_finite_or_in_furniture_is_refused(start):
    with pytest.raises(cs.WorldError, match="^start: "):
        run_trial(HOUSE, **{**GOOD, "start": start})
    check_still_valid()


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(["time_limit", "linear_speed", "angular_speed", "robot_radius", "odometry_noise"]),
       value=not_finite | not_a_number | st.floats(-10, 0, exclude_max=True) | st.just(0.0))
def test_time_limits_speeds_and_sizes_must_be_finite_and_positive(name, value):
    if name == "odometry_noise" and value == 0.0:
        value = -1.0  # no noise is allowed
    with pytest.raises(cs.OptionError, match=f"^{name}: expected"):
        run_trial(HOUSE, **{**GOOD, name: value})
    check_still_valid()


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"target": ""}, "^target: "), ({"target": None}, "^target: "), ({"backend": "optix"}, "^backend: "),
])
def test_other_bad_trial_arguments(kwargs, match):
    with pytest.raises(cs.OptionError, match=match):
        run_trial(HOUSE, **{**GOOD, **kwargs})


def test_an_error_inside_a_trial_is_raised_not_counted_as_not_found(monkeypatch):
    # only the robot boxed in by its own map ends a trial early; a map error of any other
    # origin is the caller's to see
    from chainsearch.search import RandomPolicy, policy

    class Broken(RandomPolicy):
        def decide(self, searcher, grid, pose):
            raise cs.MapError("a bug in a method")

    monkeypatch.setitem(policy._METHODS, "random", Broken)
    with pytest.raises(cs.MapError, match="a bug in a method"):
        run_trial(HOUSE, **GOOD)


@pytest.fixture(scope="module")
def grid():
    data = np.zeros((40, 60), dtype=np.int8)
    data[:, :2] = data[:, -2:] = data[:2] = data[-2:] = 100  # 3 m x 2 m room, walls 10 cm
    data[10:20, 20:30] = 100  # a solid block, 0.5 m square
    return cs.OccupancyGrid(data, 0.05, (0.0, 0.0, 0.0))


class TestRealMapObjects:
    """Objects of a user's own map: outside it, not finite, or buried in occupied cells."""

    ROOMS = [("kitchen", [(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)])]

    @pytest.mark.parametrize(("obj", "match"), [
        ({"category": "mug", "x": 9.0, "y": 1.0}, "outside the map"),
        ({"category": "mug", "x": math.nan, "y": 1.0}, "expected finite x"),
        ({"category": "mug", "x": 1.0, "y": 1.0, "size": (0.1, -0.1, 0.1)}, "three positive sizes"),
        ({"category": "mug", "x": 1.25, "y": 0.75, "size": (0.1, 0.1, 0.1)}, "no free pose 0.6 to 3.5 m away sees it"),
        ({"category": "mug", "x": "near", "y": 1.0}, "expected category, x and y"),
    ])
    def test_refused_naming_the_object(self, grid, obj, match):
        from chainsearch.world.from_map import house_from_grid

        ok = {"category": "kettle", "x": 0.5, "y": 1.5}
        before = grid.copy()
        with pytest.raises(cs.DataError, match=rf"objects\[1\] .*{match}|objects\[1\]: {match}"):
            house_from_grid(grid, rooms=self.ROOMS, objects=[ok, obj])
        assert grid == before
        house = house_from_grid(grid, rooms=self.ROOMS, objects=[ok])  # the grid is still usable
        assert [o.category for o in house.objects] == ["kettle"]

    @pytest.mark.parametrize("room", [("kitchen", [(0, 0), (1, 0)]), ("kitchen", [(0, 0), (1, math.nan), (1, 1)]),
                                      ("kitchen", [(0, 0), (1, 1), (2, 2)])])
    def test_degenerate_rooms_are_refused(self, grid, room):
        from chainsearch.world.from_map import house_from_grid

        with pytest.raises(cs.DataError, match=r"rooms\[0\]"):
            house_from_grid(grid, rooms=[room], objects=[])
