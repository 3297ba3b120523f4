"""The node map's tracing against skan's ``Skeleton``: the same paths, pixel for pixel."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage
from skan import Skeleton

import chainsearch as cs
from chainsearch.maps import safe_space
from chainsearch.maps._thin import thin_lee
from chainsearch.maps.nodemap import skeleton_paths
from chainsearch.world.sensors import true_grid


def same_as_skan(img):
    try:
        sk = Skeleton(img)
    except ValueError:  # skan cannot trace some clusters of pixels (three in an L): nor can we
        with pytest.raises(ValueError):
            skeleton_paths(img)
        return None
    paths, coords = skeleton_paths(img)
    assert paths.shape == sk.paths.shape
    np.testing.assert_array_equal(paths.indptr, sk.paths.indptr)
    np.testing.assert_array_equal(paths.indices, sk.paths.indices)
    np.testing.assert_array_equal(coords, sk.coordinates)
    return paths, coords


@settings(max_examples=200, deadline=None)
@given(arrays(bool, st.tuples(st.integers(2, 30), st.integers(2, 30))).filter(lambda a: a.sum() > 1))
def test_any_image_is_traced_as_skan_traces_it(img):
    # pixel noise: clusters of junction pixels everywhere, where the spanning tree decides
    same_as_skan(img)


@settings(max_examples=100, deadline=None)
@given(arrays(bool, st.tuples(st.integers(8, 60), st.integers(8, 60))), st.integers(1, 3))
def test_skeletons_of_blobby_images_are_traced_as_skan_traces_them(img, smooth):
    img = ndimage.binary_closing(ndimage.binary_opening(img, iterations=smooth), iterations=smooth)
    skel = thin_lee(img)
    if skel.sum() < 2:
        return
    traced = same_as_skan(skel)
    assert traced is not None  # a thinned image is always traced
    paths, coords = traced
    # every skeleton pixel lies on some path, and a path's consecutive pixels are neighbours
    assert set(paths.indices) == set(range(len(coords)))
    for i in range(paths.shape[0]):
        p = coords[paths.indices[paths.indptr[i]:paths.indptr[i + 1]]]
        assert np.abs(np.diff(p, axis=0)).max(initial=0) <= 1


@pytest.mark.parametrize("name", ["eval-s1-00", "eval-floor-03"])
def test_the_skeleton_of_a_shipped_house_is_traced_as_skan_traces_it(name):
    same_as_skan(thin_lee(safe_space(true_grid(cs.datasets.house(name)), 0.2)))


def test_the_skeleton_of_a_real_slam_map_is_traced_as_skan_traces_it():
    grid = cs.maps.OccupancyGrid.from_ros(cs.datasets.path("real", "aws-small-house", "map.yaml"))
    same_as_skan(thin_lee(safe_space(grid, 0.2)))


def test_a_node_map_is_the_same_with_skans_own_tracing(monkeypatch):
    import chainsearch.maps.nodemap as nodemap

    grid = true_grid(cs.datasets.house("eval-floor-01"))
    ours = cs.maps.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)

    def skans(skel):
        sk = Skeleton(skel)
        return sk.paths, sk.coordinates

    monkeypatch.setattr(nodemap, "skeleton_paths", skans)
    theirs = cs.maps.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)
    assert list(ours.nodes(data="xy")) == list(theirs.nodes(data="xy"))
    assert list(ours.edges(data="length")) == list(theirs.edges(data="length"))
