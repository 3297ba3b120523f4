import functools
import math
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from shapely.geometry import Polygon

import chainsearch as cs
from chainsearch.world.poses import sample_free_pose
from chainsearch._datasets import dataset_path
from chainsearch.maps import OccupancyGrid
from chainsearch.world import Camera, House, Lidar, Robot, Room, WorldObject, empty_grid, generate_house, render_labels
from chainsearch.world.geometry import World
from chainsearch.world.generate import object_table
from chainsearch.exceptions import MapError

HOUSE_DIR = dataset_path("real", "aws-small-house")   # a copy of ../shared/data/real/aws_small_house


def box_room(objects=(), inner_wall=None):
    """A 6 m x 4 m room; optionally a wall segment inside it."""
    rooms = [Room("living room", ((0, 0), (6, 0), (6, 4), (0, 4)))]
    t = 0.05
    walls = [((-t, -t), (6 + t, -t), (6 + t, t), (-t, t)), ((-t, 4 - t), (6 + t, 4 - t), (6 + t, 4 + t), (-t, 4 + t)),
             ((-t, -t), (t, -t), (t, 4 + t), (-t, 4 + t)), ((6 - t, -t), (6 + t, -t), (6 + t, 4 + t), (6 - t, 4 + t))]
    if inner_wall is not None:
        walls.append(inner_wall)
    return House("box", rooms, walls, [], list(objects))


MUG = WorldObject("mug_1", "mug", "object", 0, 4.0, 2.0, 0.0, (0.1, 0.1, 0.12))


def test_camera_never_sees_an_object_behind_a_wall():
    wall = ((3.0, 1.0), (3.1, 1.0), (3.1, 3.0), (3.0, 3.0))
    house = box_room([MUG], inner_wall=wall)
    cam = Camera(false_negative=0.0, false_positive=0.0, range_m=5.0)
    for seed in range(20):
        det = cam.detect(house.world, (1.0, 2.0, 0.0), seed=seed)
        assert "mug" not in det.categories and det.visible == ()
    assert "mug" in Camera(false_negative=0.0, false_positive=0.0).detect(box_room([MUG]).world, (1.0, 2.0, 0.0)).categories


def test_camera_does_not_see_through_a_cabinet():
    cabinet = WorldObject("wardrobe_1", "wardrobe", "furniture", 0, 3.0, 2.0, 0.0, (0.6, 1.2, 2.0))
    house = box_room([MUG, cabinet])
    assert Camera().visible_objects(house.world, (1.0, 2.0, 0.0)).tolist() == [1]  # the wardrobe only


@pytest.mark.parametrize("bearing_deg, seen", [(0, True), (21, True), (24, False), (-21, True), (-24, False), (180, False)])
def test_field_of_view_edges(bearing_deg, seen):
    r = 2.5
    b = math.radians(bearing_deg)
    mug = WorldObject("mug_1", "mug", "object", 0, 3.0 + r * math.cos(b), 2.0 + r * math.sin(b) if abs(bearing_deg) < 90 else 2.0, 0.0, (0.02, 0.02, 0.12))
    if bearing_deg == 180:
        mug = WorldObject("mug_1", "mug", "object", 0, 1.0, 2.0, 0.0, (0.02, 0.02, 0.12))
    house = box_room([mug])
    vis = Camera(range_m=5.0).visible_objects(house.world, (3.0, 2.0, 0.0))
    assert (len(vis) == 1) == seen


def test_range_limit_and_noise_rates():
    house = box_room([MUG])
    assert not Camera(range_m=2.0).visible_objects(house.world, (1.0, 2.0, 0.0)).size
    cam = Camera(false_negative=0.3, false_positive=0.2)
    vocab = ["mug", "sofa", "bed", "toilet", "pen"]
    hits = [cam.detect(house.world, (1.0, 2.0, 0.0), seed=s, categories=vocab) for s in range(2000)]
    miss = np.mean(["mug" not in h.categories for h in hits])
    false = np.mean([len(h.categories - {"mug"}) / 4 for h in hits])
    assert miss == pytest.approx(0.3, abs=0.04) and false == pytest.approx(0.2, abs=0.03)
    a = cam.detect(house.world, (1.0, 2.0, 0.0), seed=5, categories=vocab)
    assert a == cam.detect(house.world, (1.0, 2.0, 0.0), seed=5, categories=vocab)


def test_lidar_on_a_box_room_gives_the_right_grid():
    house = box_room()
    grid = empty_grid(house, resolution=0.05, margin=0.5)
    lidar = Lidar(beams=720, range_m=10.0)
    pose = (3.0, 2.0, 0.3)
    ranges = lidar.scan(house.world, pose)
    # distances to the walls' inner faces
    ang = 0.3 + np.linspace(0, 2 * np.pi, 720, endpoint=False)
    with np.errstate(divide="ignore"):
        tx = np.where(np.cos(ang) > 0, (5.95 - 3.0) / np.cos(ang), (0.05 - 3.0) / np.cos(ang))
        ty = np.where(np.sin(ang) > 0, (3.95 - 2.0) / np.sin(ang), (0.05 - 2.0) / np.sin(ang))
    np.testing.assert_allclose(ranges, np.minimum(np.abs(tx), np.abs(ty)), atol=1e-6)
    lidar.update(grid, pose, ranges)
    inside = grid.world_to_cell([[0.5, 0.5], [5.5, 3.5], [3.0, 2.0]])
    assert (grid.data[inside[:, 0], inside[:, 1]] == 0).all()
    walls = grid.world_to_cell([[3.0, 3.97], [5.97, 2.0], [0.03, 1.0]])
    assert (grid.data[walls[:, 0], walls[:, 1]] == 100).all()
    outside = grid.world_to_cell([[3.0, 4.3], [-0.3, 2.0]])
    assert (grid.data[outside[:, 0], outside[:, 1]] == -1).all()
    nm = cs.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)
    assert nx.is_connected(nm)


class _Recorder:
    """Stands in for a world and keeps every ray the sensors cast through it."""

    def __init__(self, world):
        self.world, self.house = world, world.house
        self.object_instance, self.instances = world.object_instance, world.instances
        self.rays = []

    def first_hits(self, origins, directions):
        self.rays.append((np.asarray(origins, float).reshape(-1, 3), np.asarray(directions, float).reshape(-1, 3)))
        return self.world.first_hits(origins, directions)


@pytest.mark.parametrize("name", ["eval-s0-00", "eval-s2-07", "eval-s4-03"])
def test_embree_and_numpy_backends_agree_on_the_sensors_rays(name):
    # origins where the robot can stand, rays exactly as the lidar, the camera's occlusion check,
    # its floor fan and a label image cast them: the same instance hit or missed by every ray,
    # and distances within 1e-9 m (both compute the hit in 64 bits on the same triangle's plane;
    # they differ by rounding, about 1e-15 m per metre)
    house = House.load(dataset_path("houses", "eval", f"{name}.json"))
    rec = _Recorder(World(house, backend="embree"))
    rng = np.random.default_rng(0)
    for _ in range(6):
        pose = sample_free_pose(house, rng)
        Lidar().scan(rec, pose)
        Camera().visible_objects(rec, pose)
        Camera().floor_polygon(rec, pose)
        render_labels(rec, pose, width=16, height=12)
    origins = np.concatenate([o for o, _ in rec.rays])
    dirs = np.concatenate([d for _, d in rec.rays])
    a = World(house, backend="embree").first_hits(origins, dirs)
    b = World(house, backend="numpy").first_hits(origins, dirs)
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(np.isfinite(a[0]), np.isfinite(b[0]))
    hit = np.isfinite(a[0])
    assert hit.mean() > 0.9
    np.testing.assert_allclose(a[0][hit], b[0][hit], rtol=0, atol=1e-9)


def test_a_ray_in_the_plane_of_a_face_is_refused_with_the_face_named():
    kettle = WorldObject("kettle_0", "kettle", "object", 0, 3.0, 2.0, 0.0, (0.2, 0.2, 0.25))
    house = box_room([kettle])
    for backend in ("embree", "numpy"):
        world = World(house, backend=backend)
        with pytest.raises(cs.WorldError, match=r"ray height 0.25 m.*object 'kettle_0' at z = 0.25"):
            Lidar(height=0.25).scan(world, (1.0, 2.0, 0.0))
        with pytest.raises(cs.WorldError, match="0.0005 m from the face of object 'kettle_0'"):
            Lidar(height=0.2505).scan(world, (1.0, 2.0, 0.0))
        ranges = Lidar().scan(world, (1.0, 2.0, 0.0))  # 0.245 m: the kettle is seen, 1.9 m ahead
        assert ranges[0] == pytest.approx(1.9)
    with pytest.raises(cs.WorldError, match="finite"):
        World(house).first_hits([[1.0, 2.0, np.nan]], [[1.0, 0.0, 0.0]])
    with pytest.raises(cs.WorldError, match="backend"):
        World(house, backend="optix")


def test_walls_are_one_solid_welded_into_the_floor():
    house = House.load(dataset_path("houses", "eval", "eval-s0-00.json"))
    world = World(house)
    walls = [i for i in world.instances if i.kind == "wall"]
    assert len(walls) < len(house.walls)  # the overlapping wall polygons are merged
    wall_faces = world.mesh.vertices[world.mesh.faces[np.isin(world.face_instance,
                                                                [k for k, i in enumerate(world.instances)
                                                                 if i.kind == "wall"])]]
    assert wall_faces[..., 2].min() == pytest.approx(-cs.world.geometry.FLOOR_THICKNESS)


@pytest.mark.parametrize("structure", range(5))
def test_generated_houses_are_valid(structure):
    house = generate_house(structure, seed=11)
    assert nx.is_connected(house.room_graph())
    wall_polys = [Polygon(w) for w in house.walls]
    for o in house.objects:
        fp = o.footprint()
        assert house.rooms[o.room].shape.contains(fp), o
        assert not any(fp.intersects(w) for w in wall_polys), o
    xmin, ymin, xmax, ymax = house.bounds()
    size = (xmax - xmin, ymax - ymin)
    assert size == ((22.0, 14.5) if structure == 4 else (13.5, 9.0))


@pytest.mark.parametrize("seed, size", [(3, (40.0, 25.0)), (4, (30.0, 18.0)), (5, (24.0, 12.0))])
def test_generated_floors_are_valid(seed, size):
    from chainsearch.world import FLOOR_ROOMS, generate_floor

    floor = generate_floor(seed, size=size)
    graph = floor.room_graph()
    assert nx.is_connected(graph)
    assert floor.rooms[0].category == "corridor" and {r.category for r in floor.rooms} <= set(FLOOR_ROOMS)
    # the corridor is the only way between units: without it, one component per door it has
    assert nx.is_tree(graph)
    units = graph.copy()
    units.remove_node(0)
    assert nx.number_connected_components(units) == graph.degree(0) >= 6
    assert 20 <= len(floor.rooms) <= 40 or size[0] * size[1] < 500
    assert floor.floor_area() == pytest.approx(size[0] * size[1])
    union = __import__("shapely.ops", fromlist=["unary_union"]).unary_union([r.shape for r in floor.rooms])
    assert union.area == pytest.approx(size[0] * size[1])  # the rooms tile the floor
    wall_polys = [Polygon(w) for w in floor.walls]
    for o in floor.objects:
        fp = o.footprint()
        assert floor.rooms[o.room].shape.contains(fp), o
        assert not any(fp.intersects(w) for w in wall_polys), o
    for r in floor.rooms[1:]:
        xs = [x for x, _ in r.polygon]
        assert max(xs) - min(xs) >= 2.0 - 1e-9  # every room at least 2 m wide
    assert generate_floor(seed, size=size) == floor


def test_bad_floor_sizes_are_map_errors_naming_them():
    from chainsearch.world import generate_floor

    with pytest.raises(MapError, match="corridor"):
        generate_floor(0, size=(40.0, 10.0), corridor=2.0)  # units 4 m deep
    with pytest.raises(MapError, match="unit_width"):
        generate_floor(0, size=(40.0, 22.0), unit_width=(9.0, 6.0))


def test_shipped_floors_are_large_and_follow_their_script():
    import importlib.util

    names = cs.datasets.house_names("eval-floors")
    assert len(names) == 10 and len(cs.datasets.house_names("train-floors")) == 6
    areas = [cs.datasets.house(n).floor_area() for n in names]
    assert min(areas) >= 500 and max(areas) >= 1000 - 1e-6
    spec = importlib.util.spec_from_file_location("make_floors", Path(__file__).parents[2] / "training" / "make_floors.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    from chainsearch.world import generate_floor

    assert generate_floor(mod.EVAL_SEED + 3, size=mod.EVAL_SIZES[3], name=names[3]) == cs.datasets.house(names[3])
    params = cs.datasets.floor_parameters()
    assert params.rooms[-1] == "corridor" and params.categories == cs.datasets.default_parameters().categories


def test_same_seed_same_house_detections_and_images(tmp_path):
    a, b = generate_house(2, seed=7), generate_house(2, seed=7)
    assert a.to_dict() == b.to_dict() and a.to_dict() != generate_house(2, seed=8).to_dict()
    path = a.save(tmp_path / "h.json")
    c = House.load(path)
    assert c.to_dict() == a.to_dict()
    pose = (3.0, 6.0, 0.0)
    assert Camera().detect(a.world, pose, seed=1) == Camera().detect(c.world, pose, seed=1)
    np.testing.assert_array_equal(render_labels(a.world, pose, width=32, height=24), render_labels(c.world, pose, width=32, height=24))


def test_shipped_evaluation_houses_cover_every_category():
    folder = dataset_path("houses", "eval")
    houses = sorted(folder.glob("*.json"))
    assert len(houses) == 60
    cats = set()
    for p in houses:
        cats |= {o["category"] for o in __import__("json").loads(p.read_text())["objects"]}
    assert cats == set(object_table()["category"])
    assert len(sorted(dataset_path("houses", "train").glob("*.json"))) == 20


def test_label_images_show_rooms_and_objects():
    house = box_room([MUG])
    labels = render_labels(house.world, (1.0, 2.0, 0.0), width=64, height=48)
    kinds = {house.world.instances[i].kind for i in np.unique(labels) if i >= 0}
    assert {"floor", "wall", "object"} <= kinds


def test_robot_time_follows_the_papers_example_and_noise_is_seeded():
    r = Robot((0.0, 0.0, 0.0))
    assert r.move([(2.0, 0.0)], math.radians(45)) == pytest.approx(3.0)
    assert r.time_s == pytest.approx(3.0) and r.path_length_m == pytest.approx(2.0)
    slow = Robot.real((0.0, 0.0, 0.0))
    assert slow.move([(0.15, 0.0)], math.radians(20)) == pytest.approx(2.0)
    a = Robot((0, 0, 0), odometry_noise=0.05, seed=3)
    b = Robot((0, 0, 0), odometry_noise=0.05, seed=3)
    a.move([(1, 0)], 0.0)
    b.move([(1, 0)], 0.0)
    assert a.pose == b.pose and a.pose != (1.0, 0.0, 0.0)


def test_bad_structure_and_bad_spec(tmp_path):
    with pytest.raises(cs.MapError, match="structure"):
        generate_house(9, seed=0)
    (tmp_path / "h.json").write_text('{"format": "chainsearch-house", "version": 1, "rooms": 3}')
    with pytest.raises(cs.FormatError, match="malformed house spec"):
        House.load(tmp_path / "h.json")


def test_house_from_a_real_ros_map():
    import pandas as pd

    objects = pd.read_csv(HOUSE_DIR / "objects.csv")
    structural = objects["model"].str.contains("Wall|Floor|Window|Door|Light|Ceiling|Curtain|Ground", case=False)
    # the models the default parameters know by category, the rest by their model names
    objects = objects[~structural].assign(
        category=lambda t: t["model"].map(cs.datasets.AWS_SMALL_HOUSE_CATEGORIES).fillna(t["model"]))
    rooms = [("living room", [(-9.5, -5.5), (0.0, -5.5), (0.0, 5.5), (-9.5, 5.5)]),
             ("kitchen", [(0.0, -5.5), (9.5, -5.5), (9.5, 5.5), (0.0, 5.5)])]
    # every listed object can be seen from some free pose (else it would be refused by name)
    house = House.from_ros_map(HOUSE_DIR / "map.yaml", rooms=rooms, objects=objects)
    assert set(objects["name"]) <= {o.name for o in house.objects} and len(house.walls) > 50
    grid = OccupancyGrid.from_ros(HOUSE_DIR / "map.yaml")
    # a lidar scan from a free node of the real map hits where the map is occupied
    nm = cs.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)
    x, y = next(d["xy"] for _, d in nm.nodes(data=True) if d["kind"] == "branch")
    lidar = Lidar(range_m=25.0)
    ranges = lidar.scan(house.world, (x, y, 0.0))
    assert np.isfinite(ranges).mean() > 0.9
    ang = np.linspace(0, 2 * np.pi, lidar.beams, endpoint=False)
    ok = np.isfinite(ranges)
    hits = grid.world_to_cell(np.column_stack([x + np.cos(ang[ok]) * (ranges[ok] + 0.02), y + np.sin(ang[ok]) * (ranges[ok] + 0.02)]))
    from scipy.ndimage import binary_dilation

    # (or unknown: furniture's insides, and what the map never saw, are solid); the rest hit
    # listed objects standing where the map drew free floor (0.3 m boxes of the models the
    # catalogue does not know: a balcony table, portraits leaning on the floor)
    occ = binary_dilation(~grid.free(), iterations=2)
    assert occ[hits[:, 0], hits[:, 1]].mean() > 0.85
    seen = set()
    for _, d in list(nm.nodes(data=True))[::5]:
        for k in range(8):
            seen |= Camera().detect(house.world, (*d["xy"], k * math.pi / 4), seed=0).visible_categories
    assert len(seen) >= 5


def test_training_scripts_reproduce_the_shipped_tables_shape_and_vocabulary(tmp_path):
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "pairs.csv"
    subprocess.run([sys.executable, str(root / "training" / "collect_pairs.py"), "--houses-dir",
                    str(root / "datasets" / "houses" / "train"), "--houses", "1", "--pairs", "15", "-o", str(out),
                    "--images", str(tmp_path / "img")], check=True, capture_output=True)
    params_path = tmp_path / "params.json"
    subprocess.run([sys.executable, str(root / "training" / "fit.py"), str(out), "-o", str(params_path)],
                   check=True, capture_output=True)
    mine = cs.SearchParameters.load(params_path)
    shipped = cs.SearchParameters.load(dataset_path("params", "default.json"))
    assert mine.rooms == shipped.rooms and mine.categories == shipped.categories
    assert mine.object_given_room.shape == shipped.object_given_room.shape == (7, 40)
    assert shipped.n_pairs == 6000
    pairs = cs.read_pairs(out)
    assert pairs["image"].map(lambda p: Path(p).exists()).all()


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), length=st.floats(12.0, 48.0), depth=st.floats(5.0, 12.0),
       corridor=st.floats(1.2, 3.0))
def test_any_floor_is_a_tree_of_rooms_that_tiles_its_footprint(seed, length, depth, corridor):
    from shapely.ops import unary_union

    from chainsearch.world import FLOOR_ROOMS, generate_floor

    width = corridor + 2 * depth

    floor = generate_floor(seed, size=(length, width), corridor=corridor, n_objects=10)
    graph = floor.room_graph()
    assert nx.is_tree(graph) and len(floor.doors) == len(floor.rooms) - 1
    assert unary_union([r.shape for r in floor.rooms]).area == pytest.approx(length * width)
    assert sum(r.shape.area for r in floor.rooms) == pytest.approx(length * width)  # no overlaps
    assert {r.category for r in floor.rooms} <= set(FLOOR_ROOMS)
    assert all(floor.rooms[o.room].shape.contains(o.footprint()) for o in floor.objects)


@settings(max_examples=25, deadline=None)
@given(xy=st.lists(st.tuples(st.floats(-2.0, 16.0), st.floats(-2.0, 11.0)), min_size=1, max_size=12),
       clearance=st.sampled_from([0.0, 0.15, 0.3, 0.6]))
def test_free_points_is_is_free_at_every_point(xy, clearance):
    house = _free_points_house()
    expected = [_fits(house, x, y, clearance) for x, y in xy]
    assert cs.world.free_points(house, xy, clearance).tolist() == expected
    assert [cs.world.is_free(house, x, y, clearance) for x, y in xy] == expected


def _fits(house, x, y, clearance):
    """The rule of ``is_free``, one shape at a time."""
    from shapely.geometry import Point
    from shapely.ops import unary_union

    from chainsearch.world.poses import ROOM_MARGIN

    p = Point(x, y)
    if not any(r.shape.covers(p) for r in house.rooms):
        return False
    if p.distance(unary_union([r.shape for r in house.rooms]).boundary) < clearance + ROOM_MARGIN:
        return False
    if any(Polygon(w).distance(p) < clearance for w in house.walls):
        return False
    return not any(o.kind == "furniture" and o.footprint().distance(p) < clearance for o in house.objects)


@functools.lru_cache(maxsize=1)
def _free_points_house():
    return cs.datasets.house("eval-s1-00")
