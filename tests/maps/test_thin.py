"""The 2-D Lee thinning against scikit-image's, pixel for pixel."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage
from skimage.morphology import skeletonize

import chainsearch as cs
from chainsearch.maps import safe_space
from chainsearch.maps._thin import thin_lee
from chainsearch.world.sensors import true_grid


def same_as_skimage(img):
    ours = thin_lee(img)
    assert ours.dtype == bool and ours.shape == img.shape
    np.testing.assert_array_equal(ours, skeletonize(img, method="lee"))
    return ours


@settings(max_examples=300, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 40), st.integers(1, 40))))
def test_any_image_thins_as_scikit_image_thins_it(img):
    same_as_skimage(img)


@settings(max_examples=100, deadline=None)
@given(arrays(bool, st.tuples(st.integers(8, 60), st.integers(8, 60))), st.integers(1, 3))
def test_blobby_images_thin_as_scikit_image_thins_them(img, smooth):
    # random images are mostly pixel noise; opened and closed they have rooms, corridors and holes
    img = ndimage.binary_closing(ndimage.binary_opening(img, iterations=smooth), iterations=smooth)
    skel = same_as_skimage(img)
    assert not (skel & ~img).any()  # thinning only removes pixels
    # and keeps each part of the image in one piece, none lost
    lab, n = ndimage.label(img, structure=np.ones((3, 3)))
    assert set(np.unique(lab[skel])) - {0} == set(range(1, n + 1))
    assert ndimage.label(skel, structure=np.ones((3, 3)))[1] == n


@pytest.mark.parametrize("name", ["eval-s1-00", "eval-floor-03"])
def test_the_free_space_of_a_shipped_house_thins_as_scikit_image_thins_it(name):
    grid = true_grid(cs.datasets.house(name))
    same_as_skimage(safe_space(grid, 0.2))


def test_the_free_space_of_a_real_slam_map_thins_as_scikit_image_thins_it():
    grid = cs.maps.OccupancyGrid.from_ros(cs.datasets.path("real", "aws-small-house", "map.yaml"))
    same_as_skimage(safe_space(grid, 0.2))


def test_a_node_map_is_the_same_with_either_thinning(monkeypatch):
    import chainsearch.maps.nodemap as nodemap

    grid = true_grid(cs.datasets.house("eval-s2-03"))
    ours = cs.maps.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)
    monkeypatch.setattr(nodemap, "thin_lee", lambda img: skeletonize(img, method="lee"))
    theirs = cs.maps.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)
    assert sorted(ours.nodes) == sorted(theirs.nodes) and sorted(map(sorted, ours.edges)) == sorted(map(sorted, theirs.edges))


@pytest.mark.parametrize("img", [np.zeros(5, bool), np.zeros((3, 4, 5), bool)])
def test_an_image_that_is_not_2d_is_refused(img):
    with pytest.raises(cs.exceptions.MapError, match="2-D"):
        thin_lee(img)


def test_empty_and_full_images():
    for img in (np.zeros((0, 4), bool), np.zeros((6, 7), bool), np.ones((6, 7), bool), np.ones((1, 1), bool)):
        same_as_skimage(img)
