"""The node map's inflation and coverage distances against scikit-image's and scipy's: the same cells."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from skimage.morphology import isotropic_dilation

import chainsearch as cs
from chainsearch.maps.nodemap import inflate
from chainsearch.world.sensors import true_grid


@settings(max_examples=300, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 40), st.integers(1, 40)), elements=st.booleans()),
       st.one_of(st.floats(0, 8), st.sampled_from([1.0, 2.0, 4.0, 4.000000000000001, 3.9999999999999996,
                                                    np.sqrt(2.0), np.sqrt(5.0), 0.2 / 0.05])))
def test_any_image_inflates_as_scikit_image_dilates_it(img, radius):
    if not img.any():  # scikit-image marks a corner of an empty image (below)
        assert not inflate(img, radius).any()
        return
    np.testing.assert_array_equal(inflate(img, radius), isotropic_dilation(img, radius))


@settings(max_examples=100, deadline=None)
@given(st.integers(5, 200), st.integers(5, 200), st.floats(0.0, 0.3), st.floats(0.5, 10), st.integers(0, 2**32 - 1))
def test_sparse_walls_inflate_as_scikit_image_dilates_them(h, w, share, radius, seed):
    img = np.random.default_rng(seed).random((h, w)) < share / 10
    img[h // 2, w // 3] = True  # at least one wall cell: the node map inflates only then
    np.testing.assert_array_equal(inflate(img, radius), isotropic_dilation(img, radius))


@pytest.mark.parametrize("name", ["eval-s0-00", "eval-floor-04"])
def test_a_shipped_houses_walls_inflate_as_scikit_image_dilates_them(name):
    grid = true_grid(cs.datasets.house(name))
    occupied = grid.occupied(65)
    for radius in (0.2 / grid.resolution, 3.0, 7.5):
        np.testing.assert_array_equal(inflate(occupied, radius), isotropic_dilation(occupied, radius))


def test_an_empty_image_inflates_to_nothing():
    # scipy's distance transform of an image without a feature puts one at a corner, so
    # isotropic_dilation marks it; safe_space inflates only a grid with an occupied cell
    assert not inflate(np.zeros((6, 7), bool), 3.0).any()
    assert inflate(np.zeros((0, 4), bool), 3.0).shape == (0, 4)


def test_bad_input_is_refused():
    with pytest.raises(cs.exceptions.MapError, match="2-D"):
        inflate(np.zeros(5, bool), 1.0)
    with pytest.raises(cs.exceptions.MapError, match="radius"):
        inflate(np.zeros((5, 5), bool), -1.0)
    with pytest.raises(cs.exceptions.MapError, match="radius"):
        inflate(np.zeros((5, 5), bool), float("nan"))


@settings(max_examples=150, deadline=None)
@given(st.integers(3, 120), st.integers(3, 120), st.integers(1, 30), st.floats(0.0, 3.0),
       st.sampled_from([0.05, 0.1, 0.025]), st.integers(0, 2**32 - 1))
def test_the_cells_far_from_every_node_are_the_distance_transforms(h, w, n, radius, res, seed):
    """The node map's coverage step: the cells farther than the radius from every node, and
    how far, as ``distance_transform_edt`` gives them."""
    from scipy.ndimage import distance_transform_edt

    from chainsearch.maps._coverage import _far_from

    rng = np.random.default_rng(seed)
    mask = rng.random((h, w)) < 0.7
    seeds = np.stack([rng.integers(0, h, n), rng.integers(0, w, n)], axis=1)
    grid = np.zeros((h, w), bool)
    grid[seeds[:, 0], seeds[:, 1]] = True
    dist = distance_transform_edt(~grid) * res
    dist[~mask] = 0.0
    cells, far = _far_from(mask, seeds, res, radius)
    np.testing.assert_array_equal(cells, np.argwhere(dist > radius))
    np.testing.assert_array_equal(far, dist[dist > radius])


@pytest.mark.parametrize("radius", [-1.0, float("nan"), float("inf")])
def test_a_bad_coverage_radius_is_refused(radius):
    data = np.zeros((40, 60), dtype=np.int8)
    data[[0, -1], :] = data[:, [0, -1]] = 100
    with pytest.raises(cs.exceptions.MapError, match="coverage_radius"):
        cs.maps.build_node_map(cs.OccupancyGrid(data, 0.05), robot_radius=0.1, waypoint_spacing=1.0,
                               coverage_radius=radius)


@settings(max_examples=150, deadline=None)
@given(st.integers(3, 80), st.integers(3, 80), st.integers(1, 25), st.floats(0.0, 2.0), st.integers(0, 2**32 - 1))
def test_frontier_nodes_are_those_a_kd_tree_finds(h, w, n, distance, seed):
    """A node is a frontier node when a free cell next to unknown space lies within the
    distance: the nodes a k-d tree over the dilated unknown's free cells finds."""
    import networkx as nx
    from scipy.ndimage import binary_dilation
    from scipy.spatial import cKDTree

    from chainsearch.maps._coverage import _mark_frontiers

    rng = np.random.default_rng(seed)
    data = rng.choice(np.array([-1, 0, 0, 0, 100], dtype=np.int8), size=(h, w))
    grid = cs.OccupancyGrid(data, 0.05)
    nm = nx.Graph()
    for i in range(n):
        nm.add_node(i, cell=(int(rng.integers(0, h)), int(rng.integers(0, w))))
    _mark_frontiers(grid, nm, distance, 25)
    frontier = grid.free(25) & binary_dilation(grid.unknown(), structure=np.ones((3, 3), bool))
    if frontier.any():
        near, _ = cKDTree(np.argwhere(frontier).astype(np.float64)).query(
            np.array([nm.nodes[i]["cell"] for i in range(n)], dtype=np.float64), k=1)
        want = near * grid.resolution <= distance
    else:
        want = np.zeros(n, bool)
    assert [nm.nodes[i]["frontier"] for i in range(n)] == want.tolist()
