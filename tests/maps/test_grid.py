import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import chainsearch as cs
from chainsearch.exceptions import MapError
from chainsearch.maps import OccupancyGrid


def test_world_cell_round_trip_and_frame():
    g = OccupancyGrid(np.zeros((10, 20), np.int8), 0.1, (-1.0, -0.5, 0.0))
    cells = np.array([[0, 0], [9, 19], [4, 7]])
    np.testing.assert_array_equal(g.world_to_cell(g.cell_to_world(cells)), cells)
    np.testing.assert_allclose(g.cell_to_world([[0, 0]]), [[-0.95, -0.45]])
    assert g.extent == (-1.0, 1.0, -0.5, 0.5)


def test_rotated_origin():
    g = OccupancyGrid(np.zeros((4, 4), np.int8), 1.0, (0.0, 0.0, np.pi / 2))
    np.testing.assert_allclose(g.cell_to_world([[0, 2]]), [[-0.5, 2.5]], atol=1e-12)
    np.testing.assert_array_equal(g.world_to_cell([[-0.5, 2.5]]), [[0, 2]])


@pytest.mark.parametrize("data, match", [
    (np.zeros((0, 3)), "non-empty 2-d"),
    (np.full((2, 2), 120), "values in -1..100"),
    (np.full((2, 2), 0.5), "integer cell values"),
])
def test_bad_grids(data, match):
    with pytest.raises(cs.MapError, match=match):
        OccupancyGrid(data, 0.05)
    with pytest.raises(cs.MapError, match="resolution"):
        OccupancyGrid(np.zeros((2, 2), np.int8), 0.0)


@settings(max_examples=30, deadline=None)
@given(data=arrays(np.int8, st.tuples(st.integers(1, 30), st.integers(1, 30)), elements=st.sampled_from([-1, 0, 100])))
def test_trinary_ros_round_trip_is_exact(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("ros") / "m.yaml"
    g = OccupancyGrid(data, 0.05, (-3.25, 1.5, 0.0))
    g.to_ros(path)
    assert OccupancyGrid.from_ros(path) == g


@settings(max_examples=20, deadline=None)
@given(data=arrays(np.int8, st.tuples(st.integers(1, 20), st.integers(1, 20)), elements=st.integers(-1, 100)))
def test_raw_ros_round_trip_is_exact(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("ros") / "m.yaml"
    g = OccupancyGrid(data, 0.1, (0.0, 0.0, 0.25))
    g.to_ros(path, mode="raw", image="m.png")
    assert OccupancyGrid.from_ros(path) == g


def test_map_server_rules(tmp_path):
    from PIL import Image

    # top image row is the map's last row; negate and scale mode
    pixels = np.array([[0, 255], [128, 205]], dtype=np.uint8)
    Image.fromarray(pixels).save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text("image: m.png\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 0\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n")
    g = OccupancyGrid.from_ros(tmp_path / "m.yaml")
    assert g.data[1, 0] == 100 and g.data[1, 1] == 0  # image row 0 -> map row 1
    occ = (255 - 128) / 255
    assert g.data[0, 0] == round(1 + 98 * (occ - 0.196) / (0.65 - 0.196))
    (tmp_path / "n.yaml").write_text("image: m.png\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 1\n")
    n = OccupancyGrid.from_ros(tmp_path / "n.yaml")
    assert n.data[1, 0] == 0 and n.data[1, 1] == 100


@pytest.mark.parametrize("text, match", [
    ("resolution: 0.05\norigin: [0, 0, 0]\n", "missing field 'image'"),
    ("image: m.pgm\norigin: [0, 0, 0]\n", "missing field 'resolution'"),
    ("image: m.pgm\nresolution: fast\norigin: [0, 0, 0]\n", "field 'resolution': expected a number"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", r"field 'origin': expected \[x, y, yaw\]"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n", "field 'mode'"),
    ("image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n", "field 'image': no such file 'nothere.pgm'"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.9\n", "free_thresh"),
    (": : :\n", "not a valid YAML"),
])
def test_malformed_map_files_name_file_and_field(tmp_path, text, match):
    OccupancyGrid(np.zeros((3, 3), np.int8), 0.05).to_ros(tmp_path / "m.yaml")
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(cs.FormatError, match=match) as info:
        OccupancyGrid.from_ros(tmp_path / "bad.yaml")
    assert "bad.yaml" in str(info.value)


def test_trinary_write_refuses_probabilities_and_writes_nothing(tmp_path):
    g = OccupancyGrid(np.array([[0, 50]], np.int8), 0.05)
    with pytest.raises(cs.MapError, match="mode='raw'"):
        g.to_ros(tmp_path / "m.yaml")
    assert list(tmp_path.iterdir()) == []


def _write_map(folder, pixels8, kind: str, *, mode: str = "trinary"):
    """The 8-bit grey image ``pixels8`` saved as image kind ``kind``, and its map YAML."""
    from PIL import Image

    if kind == "L":
        im = Image.fromarray(pixels8)
    elif kind == "I;16":
        im = Image.fromarray(pixels8.astype(np.uint16) * 257)
    elif kind == "RGB":
        im = Image.fromarray(np.repeat(pixels8[..., None], 3, axis=2))
    elif kind == "RGBA":
        im = Image.fromarray(np.dstack([pixels8] * 3 + [np.full_like(pixels8, 255)]))
    elif kind == "1":
        im = Image.fromarray(pixels8 > 127).convert("1")
    else:
        raise ValueError(kind)
    name = f"map-{kind.replace(';', '')}.png"
    im.save(folder / name)
    yaml = folder / f"map-{kind.replace(';', '')}.yaml"
    yaml.write_text(f"image: {name}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nmode: {mode}\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yaml


@pytest.mark.parametrize("kind", ["I;16", "RGB", "RGBA"])
@pytest.mark.parametrize("mode", ["trinary", "scale"])
def test_every_image_kind_is_classified_by_the_same_thresholds(tmp_path, kind, mode):
    # the same shades as 8-bit grey, 16-bit grey, RGB and opaque RGBA give the same map
    pixels = np.array([[0, 40, 89, 90, 120, 204, 205, 254, 255]] * 3, dtype=np.uint8)
    want = OccupancyGrid.from_ros(_write_map(tmp_path, pixels, "L", mode=mode))
    got = OccupancyGrid.from_ros(_write_map(tmp_path, pixels, kind, mode=mode))
    np.testing.assert_array_equal(got.data, want.data)
    values = set(np.unique(want.data).tolist())
    assert values >= {-1, 0, 100} if mode == "trinary" else (values >= {0, 100} and len(values) > 3)


def test_one_bit_and_sixteen_bit_images(tmp_path):
    pixels = np.array([[0, 255, 0], [255, 255, 0]], dtype=np.uint8)
    bits = OccupancyGrid.from_ros(_write_map(tmp_path, pixels, "1"))
    np.testing.assert_array_equal(bits.data, np.flipud(np.where(pixels == 0, 100, 0)))
    # a 16-bit mid grey is unknown, not occupied (it used to be read against 255)
    from PIL import Image

    Image.fromarray(np.full((2, 2), 32768, dtype=np.uint16)).save(tmp_path / "grey16.png")
    (tmp_path / "grey16.yaml").write_text("image: grey16.png\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                         "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    assert (OccupancyGrid.from_ros(tmp_path / "grey16.yaml").data == -1).all()


@pytest.mark.parametrize("box", [(-1, 0, 2, 2), (0, 0, 0, 3), (3, 0, 2, 2), (0, 5, 2, 2)])
def test_a_crop_outside_the_grid_is_a_map_error_naming_the_box(box):
    g = OccupancyGrid(np.zeros((4, 6), dtype=np.int8), resolution=0.5, origin=(-1.0, 2.0, 0.3))
    before = g.data.copy()
    with pytest.raises(MapError, match="crop"):
        g.crop(*box)
    assert (g.data == before).all()


def test_a_crop_keeps_every_cell_in_its_place_in_a_rotated_frame():
    g = OccupancyGrid(np.arange(24, dtype=np.int8).reshape(4, 6), resolution=0.5, origin=(-1.0, 2.0, 0.3))
    sub = g.crop(1, 2, 3, 4)
    cells = np.array([[i, j] for i in range(3) for j in range(4)])
    np.testing.assert_allclose(sub.cell_to_world(cells), g.cell_to_world(cells + [1, 2]), atol=1e-12)
    assert (sub.data == g.data[1:4, 2:6]).all() and g.crop(0, 0, 4, 6) is g
