"""The house as one triangle mesh, with an instance id per triangle, and ray casting through it.

Walls are extruded from their shapely footprints, furniture and objects are boxes, and each
room's floor is a thin slab (so a ray that lands on the floor says which room it saw). Rays go
through trimesh's embree intersector when ``embreex`` imports, else through its exact numpy
intersector; both give the same first hits.
"""

from __future__ import annotations

import numpy as np

from chainsearch.world.house import WALL_HEIGHT

__all__ = ["World", "Instance", "BACKENDS"]

BACKENDS = ("embree", "numpy")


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
    """Ray casting in a :class:`~chainsearch.world.house.House`.

    Attributes
    ----------
    mesh : trimesh.Trimesh
    instances : list of Instance
        ``instances[face_instance[f]]`` is what face ``f`` belongs to.
    face_instance : ndarray of int
    object_instance : ndarray of int
        The instance id of each of ``house.objects``.
    """

    def __init__(self, house, *, backend: str | None = None) -> None:
        import trimesh
        from shapely.geometry import Polygon

        self.house = house
        meshes, instances = [], []
        for i, w in enumerate(house.walls):
            poly = Polygon(w)
            if poly.area <= 0:
                continue
            meshes.append(trimesh.creation.extrude_polygon(poly, WALL_HEIGHT))
            instances.append(Instance("wall", i, None))
        for i, r in enumerate(house.rooms):
            floor = trimesh.creation.extrude_polygon(r.shape, 0.01)
            floor.apply_translation([0, 0, -0.01])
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

    def _choose(self, backend: str | None) -> str:
        if backend is None:
            try:
                import embreex  # noqa: F401

                return "embree"
            except ImportError:
                return "numpy"
        if backend not in BACKENDS:
            raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")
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
        """First hit of each ray: (distance along the unit direction, instance id), inf / -1 for none."""
        origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        norms = np.linalg.norm(directions, axis=1, keepdims=True)
        unit = directions / np.where(norms > 0, norms, 1.0)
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
