"""The house as one triangle mesh, with an instance id per triangle, and ray casting through it.

Each room's floor is a thin slab (so a ray that lands on the floor says which room it saw); the
walls are the union of their shapely footprints, extruded from the bottom of the floor slabs to
``WALL_HEIGHT`` (welded into the floor: no seam, and no two walls with coincident faces);
furniture and objects are boxes. Rays go through trimesh's embree intersector when ``embreex``
imports, else through its exact numpy intersector.

The two backends see the same world because no sensor ray runs in the plane of a face: a
horizontal ray within `PLANE_CLEARANCE` of a horizontal face (the top of a 0.25 m object
for a lidar at 0.25 m) is refused with a [`WorldError`][chainsearch.WorldError], since
embree (32-bit) and the numpy intersector (64-bit) decide such grazing rays differently. The
shipped sensors sit half a centimetre off the centimetre grid of the object catalogue's sizes.
``benchmarks/backends.py`` measures the agreement over the evaluation houses.
"""

from __future__ import annotations

import functools

import numpy as np

from chainsearch.exceptions import WorldError
from chainsearch.world.house import WALL_HEIGHT

__all__ = ["World", "Instance", "BACKENDS", "PLANE_CLEARANCE", "FLOOR_THICKNESS", "default_backend", "provenance"]

#: The ray-cast backends, by name.
BACKENDS = ("embree", "numpy")

#: Metres a horizontal ray must keep from the plane of any horizontal face. Embree intersects
#: in 32-bit floats, whose spacing at house coordinates (up to about 25 m) is 2e-6 m: a ray
#: closer than a few micrometres to a face's plane has no well-defined first hit. One
#: millimetre is 500 times that, and far below the smallest size in the house (a 2 cm pen).
PLANE_CLEARANCE = 1e-3

#: Thickness of the floor slabs (metres), whose top is at z = 0.
FLOOR_THICKNESS = 0.01


def default_backend() -> str:
    """``"embree"`` when ``embreex`` imports, else ``"numpy"``."""
    try:
        import embreex  # noqa: F401

        return "embree"
    except ImportError:
        return "numpy"


def provenance(backend: str | None = None) -> dict[str, str]:
    """How a result is computed: the ray-cast backend and the versions of the packages that
    decide a trial (chainsearch, numpy, numba, trimesh, embreex; ``"absent"`` if not installed).

    >>> sorted(provenance())
    ['backend', 'chainsearch', 'embreex', 'numba', 'numpy', 'trimesh']
    """
    return {"backend": default_backend() if backend is None else backend, **_versions()}


@functools.lru_cache(maxsize=1)
def _versions() -> dict[str, str]:
    """The versions `provenance` reports, read from the installed metadata once per process."""
    from importlib import metadata

    out = {}
    for pkg in ("chainsearch", "numpy", "numba", "trimesh", "embreex"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "absent"
    return out


class Instance:
    """What a triangle belongs to: ``kind`` in {'wall', 'floor', 'furniture', 'object'}."""

    __slots__ = ("kind", "index", "category")

    def __init__(self, kind: str, index: int, category: str | None) -> None:
        self.kind, self.index, self.category = kind, index, category

    def __repr__(self) -> str:
        return f"<Instance {self.kind} {self.index} {self.category or ''}>"


def _box(obj):
    import trimesh

    sx, sy, sz = obj.size
    m = trimesh.creation.box((sx, sy, sz))
    t = np.eye(4)
    c, s = np.cos(obj.yaw), np.sin(obj.yaw)
    t[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    t[:3, 3] = [obj.x, obj.y, obj.z + sz / 2]
    m.apply_transform(t)
    return m


class World:
    """Ray casting in a [`House`][chainsearch.world.House].

    One trimesh mesh of the floors, walls and objects; rays go through embree when it imports,
    else trimesh's numpy intersector, and both give the same hits. ``house.world`` builds one
    on first use.

    Parameters
    ----------
    house : House
        The house.
    backend : {"embree", "numpy"}, optional
        The ray-cast backend (default: embree when it imports).

    Attributes
    ----------
    mesh : trimesh.Trimesh
        Every face of the house.
    instances : list of Instance
        ``instances[face_instance[f]]`` is what face ``f`` belongs to.
    face_instance : ndarray of int
        The instance of each face.
    object_instance : ndarray of int
        The instance id of each of ``house.objects``.

    Raises
    ------
    WorldError
        For an unknown backend, or embree when embreex does not import.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> world = cs.world.World(cs.world.generate_house(0, seed=1), backend="numpy")
    >>> dist, inst = world.first_hits(np.array([[3.0, 2.5, 0.245]]), np.array([[1.0, 0.0, 0.0]]))
    >>> world.instances[inst[0]].kind, bool(dist[0] > 0)
    ('wall', True)
    """

    def __init__(self, house, *, backend: str | None = None) -> None:
        import trimesh
        from shapely.geometry import Polygon

        from shapely.ops import unary_union

        self.house = house
        meshes, instances = [], []
        # one solid per connected piece of wall: overlapping wall polygons would leave two
        # coincident faces at every junction, and the backends would name different walls
        walls = unary_union([p for p in (Polygon(w).buffer(0) for w in house.walls) if p.area > 0])
        for i, poly in enumerate(getattr(walls, "geoms", [walls] if not walls.is_empty else [])):
            wall = trimesh.creation.extrude_polygon(poly, WALL_HEIGHT + FLOOR_THICKNESS)
            wall.apply_translation([0, 0, -FLOOR_THICKNESS])
            meshes.append(wall)
            instances.append(Instance("wall", i, None))
        for i, r in enumerate(house.rooms):
            floor = trimesh.creation.extrude_polygon(r.shape, FLOOR_THICKNESS)
            floor.apply_translation([0, 0, -FLOOR_THICKNESS])
            meshes.append(floor)
            instances.append(Instance("floor", i, r.category))
        self.object_instance = np.zeros(len(house.objects), dtype=np.int64)
        for i, o in enumerate(house.objects):
            self.object_instance[i] = len(instances)
            meshes.append(_box(o))
            instances.append(Instance(o.kind, i, o.category))
        counts = [len(m.faces) for m in meshes]
        self.mesh = trimesh.util.concatenate(meshes)
        self.face_instance = np.repeat(np.arange(len(meshes)), counts)
        self.instances = instances
        self.backend = self._choose(backend)
        # the heights of the horizontal faces, and whose they are, for the grazing-ray check
        normals = self.mesh.face_normals
        flat = np.flatnonzero(np.abs(normals[:, 2]) > 1 - 1e-9)
        # each height once (the first face there names its owner), padded so every ray has a
        # plane below and above it
        z, first = np.unique(self.mesh.vertices[self.mesh.faces[flat, 0], 2], return_index=True)
        self._plane_z = np.concatenate([[-np.inf], z, [np.inf]])
        self._plane_owner = np.concatenate([[-1], self.face_instance[flat[first]], [-1]])

    def _check_grazing(self, origins: np.ndarray, unit: np.ndarray) -> None:
        """Refuse horizontal rays that run within `PLANE_CLEARANCE` of a horizontal face."""
        flat = np.flatnonzero(np.abs(unit[:, 2]) < 1e-12)
        if not flat.size:
            return
        z = origins[flat, 2]
        pz = self._plane_z
        k = np.clip(np.searchsorted(pz, z), 1, len(pz) - 1)
        near = np.where(z - pz[k - 1] < pz[k] - z, k - 1, k)
        gap = np.abs(pz[near] - z)
        bad = np.flatnonzero(gap < PLANE_CLEARANCE)
        if bad.size:
            j = bad[0]
            inst = self.instances[self._plane_owner[near[j]]]
            owner = inst.kind if inst.kind in ("wall", "floor") else f"{inst.kind} {self.house.objects[inst.index].name!r}"
            raise WorldError(
                f"ray height {z[j]:.6g} m: a horizontal ray must keep {PLANE_CLEARANCE} m from the plane of every "
                f"horizontal face, got {gap[j]:.3g} m from the face of {owner} at z = {pz[near[j]]:.6g} m "
                "(the ray-cast backends decide such grazing rays differently); move the sensor")

    def _choose(self, backend: str | None) -> str:
        if backend is None:
            return default_backend()
        if backend not in BACKENDS:
            raise WorldError(f"backend: expected one of {BACKENDS}, got {backend!r}")
        return backend

    def _intersector(self):
        if self.backend == "embree":
            from trimesh.ray.ray_pyembree import RayMeshIntersector
        else:
            from trimesh.ray.ray_triangle import RayMeshIntersector
        key = f"_ray_{self.backend}"
        if not hasattr(self, key):
            setattr(self, key, RayMeshIntersector(self.mesh))
        return getattr(self, key)

    def first_hits(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First hit of each ray: (distance along the unit direction, instance id), inf / -1 for none.

        Raises
        ------
        WorldError
            For a horizontal ray within `PLANE_CLEARANCE` of the plane of a horizontal
            face, or a ray with a non-finite origin or a zero or non-finite direction.
        """
        origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        if len(origins) != len(directions):
            raise WorldError(f"rays: expected as many origins as directions, got {len(origins)} and {len(directions)}")
        norms = np.linalg.norm(directions, axis=1, keepdims=True)
        if not (np.isfinite(origins).all() and np.isfinite(norms).all() and (norms > 0).all()):
            raise WorldError("rays: expected finite origins and finite non-zero directions, got NaN, inf or zero")
        unit = directions / norms
        self._check_grazing(origins, unit)
        ray = self._intersector()
        dist = np.full(len(origins), np.inf)
        inst = np.full(len(origins), -1, dtype=np.int64)
        if not len(origins):
            return dist, inst
        loc, ray_idx, tri = ray.intersects_location(origins, unit, multiple_hits=False)
        if len(ray_idx):
            d = np.einsum("ij,ij->i", loc - origins[ray_idx], unit[ray_idx])
            # keep the nearest hit per ray (the numpy backend may return several)
            order = np.lexsort((d, ray_idx))
            ray_idx, d, tri = ray_idx[order], d[order], tri[order]
            first = np.concatenate([[True], ray_idx[1:] != ray_idx[:-1]])
            dist[ray_idx[first]] = d[first]
            inst[ray_idx[first]] = self.face_instance[tri[first]]
        return dist, inst
