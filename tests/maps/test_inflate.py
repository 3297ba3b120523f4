"""The node map's inflation against scikit-image's isotropic dilation: the same cells."""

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
