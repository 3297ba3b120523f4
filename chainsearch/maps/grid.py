"""Occupancy grids in the ROS ``nav_msgs/OccupancyGrid`` convention, and ROS map_server files.

Cells hold int8 values: ``-1`` unknown, ``0`` free, ``100`` occupied, occupancy probabilities in
percent in between. Row 0 is the *bottom* row of the map (the cell at ``origin``), as in ROS;
images on disk have their top row first, so reading and writing flips the rows.
"""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from chainsearch._utils import atomic_write_bytes, atomic_write_text, read_document
from chainsearch.exceptions import FormatError, MapError

__all__ = ["OccupancyGrid", "UNKNOWN", "FREE", "OCCUPIED"]

UNKNOWN, FREE, OCCUPIED = -1, 0, 100
_MODES = ("trinary", "scale", "raw")


def _shade(im) -> tuple[np.ndarray, np.ndarray]:
    """How bright each pixel is, from 0.0 (black) to 1.0 (white), and its opacity, for every
    kind of image map_server reads: grey of any depth (1, 8 or 16 bits) scaled by its largest
    value, colour as the mean of its colour channels. (nav2's map_server also averages the
    opacity into the shade in trinary mode, so that an opaque RGBA map reads darker than the
    same RGB map; here an image reads the same whatever kind it is saved as.)"""
    kind = im.mode
    if kind == "P":
        kind, im = ("RGBA", im.convert("RGBA")) if "transparency" in im.info else ("RGB", im.convert("RGB"))
    if kind == "1":
        return np.asarray(im, dtype=np.float64), np.ones(im.size[::-1])
    if kind in ("L", "LA", "RGB", "RGBA"):
        px = np.asarray(im, dtype=np.float64) / 255.0
        if kind == "L":
            return px, np.ones(px.shape)
        colour, alpha = (px[..., :-1], px[..., -1]) if kind in ("LA", "RGBA") else (px, np.ones(px.shape[:2]))
        return colour.mean(axis=-1) if colour.ndim == 3 else colour, alpha
    if kind.startswith("I;16") or kind == "I":
        px = np.asarray(im, dtype=np.float64)
        if px.size and (px.min() < 0 or px.max() > 65535):
            raise FormatError(f"expected 16-bit grey values in 0..65535, got {px.min():g}..{px.max():g}")
        return px / 65535.0, np.ones(px.shape)
    raise FormatError(f"image mode {im.mode!r}: expected 1-bit, 8- or 16-bit grey, RGB or RGBA (as map_server reads)")


#: The metres per cell a grid may have: a millimetre to a hundred metres (finer cells make coordinates
#: meaningless, coarser ones no map of a building).
RESOLUTIONS = (1e-3, 100.0)


@dataclass(eq=False)
class OccupancyGrid:
    """An occupancy grid with its metric frame.

    Parameters
    ----------
    data : (H, W) array_like of int8
        ``-1`` unknown, ``0..100`` occupancy in percent; row 0 is the bottom of the map.
    resolution : float
        Metres per cell.
    origin : (x, y, yaw)
        Pose of the lower-left corner of cell (0, 0) in the map frame (metres, radians).

    Examples
    --------
    >>> g = OccupancyGrid(np.zeros((4, 6), dtype=np.int8), resolution=0.5, origin=(-1.0, 2.0, 0.0))
    >>> g.cell_to_world([[0, 0], [3, 5]]).tolist()
    [[-0.75, 2.25], [1.75, 3.75]]
    >>> g.world_to_cell([[1.7, 3.7]]).tolist()
    [[3, 5]]
    """

    data: np.ndarray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        arr = np.asarray(self.data)
        if arr.ndim != 2 or arr.size == 0:
            raise MapError(f"OccupancyGrid data: expected a non-empty 2-d array, got shape {arr.shape}")
        if not np.issubdtype(arr.dtype, np.integer):
            if not np.isfinite(arr).all() or not np.array_equal(arr, np.round(arr)):
                raise MapError("OccupancyGrid data: expected integer cell values")
        if ((arr < -1) | (arr > 100)).any():
            bad = arr[(arr < -1) | (arr > 100)][0]
            raise MapError(f"OccupancyGrid data: expected values in -1..100, got {bad}")
        self.data = np.ascontiguousarray(arr, dtype=np.int8)
        if isinstance(self.resolution, (bool, np.bool_)) or not isinstance(self.resolution, (int, float, np.floating)) \
                or not RESOLUTIONS[0] <= self.resolution <= RESOLUTIONS[1]:
            raise MapError(f"OccupancyGrid resolution: expected metres per cell from {RESOLUTIONS[0]:g} to "
                           f"{RESOLUTIONS[1]:g}, got {self.resolution!r}")
        self.resolution = float(self.resolution)
        origin = tuple(float(v) for v in self.origin)
        if len(origin) == 2:
            origin = (*origin, 0.0)
        if len(origin) != 3 or not all(math.isfinite(v) for v in origin):
            raise MapError(f"OccupancyGrid origin: expected (x, y, yaw), got {self.origin!r}")
        self.origin = origin

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        return self.data.shape  # type: ignore[return-value]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of the grid in the map frame (for yaw 0)."""
        h, w = self.shape
        ox, oy, _ = self.origin
        return ox, ox + w * self.resolution, oy, oy + h * self.resolution

    def cell_to_world(self, cells) -> np.ndarray:
        """Centres of cells ``[[row, col], ...]`` in the map frame: ``[[x, y], ...]`` metres."""
        rc = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
        ox, oy, yaw = self.origin
        # column by column, without np.stack (the node map calls it once per node)
        local = np.empty_like(rc)
        local[:, 0] = (rc[:, 1] + 0.5) * self.resolution
        local[:, 1] = (rc[:, 0] + 0.5) * self.resolution
        if yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            local = local @ np.array([[c, s], [-s, c]])
        local[:, 0] += ox
        local[:, 1] += oy
        return local

    def world_to_cell(self, xy) -> np.ndarray:
        """Cells ``[[row, col], ...]`` holding the points ``[[x, y], ...]`` (may lie outside the grid)."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2) - self.origin[:2]
        yaw = self.origin[2]
        if yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            p = p @ np.array([[c, -s], [s, c]])
        return np.floor(p[:, ::-1] / self.resolution).astype(np.int64)

    def crop(self, r0: int, c0: int, h: int, w: int) -> "OccupancyGrid":
        """The sub-grid of rows ``r0:r0+h`` and columns ``c0:c0+w``, in the same map frame (a
        cell keeps its place in the world); the grid itself when that is all of it.

        Raises
        ------
        MapError
            For a box that is empty or not inside the grid.

        Examples
        --------
        >>> g = OccupancyGrid(np.zeros((4, 6), dtype=np.int8), resolution=0.5, origin=(-1.0, 2.0, 0.0))
        >>> sub = g.crop(1, 2, 2, 3)
        >>> sub.shape, sub.cell_to_world([[0, 0]]).tolist() == g.cell_to_world([[1, 2]]).tolist()
        ((2, 3), True)
        """
        H, W = self.shape
        r0, c0, h, w = (int(v) for v in (r0, c0, h, w))
        if not (0 <= r0 and 0 <= c0 and h > 0 and w > 0 and r0 + h <= H and c0 + w <= W):
            raise MapError(f"crop: expected a non-empty box inside the grid's {H} x {W} cells, got rows "
                           f"{r0}..{r0 + h}, columns {c0}..{c0 + w}")
        if (r0, c0, h, w) == (0, 0, H, W):
            return self
        ox, oy, yaw = self.origin
        dx, dy = c0 * self.resolution, r0 * self.resolution
        c, s = math.cos(yaw), math.sin(yaw)
        origin = (ox + c * dx - s * dy, oy + s * dx + c * dy, yaw)
        return OccupancyGrid(self.data[r0: r0 + h, c0: c0 + w], self.resolution, origin)

    def contains(self, cells) -> np.ndarray:
        rc = np.asarray(cells).reshape(-1, 2)
        h, w = self.shape
        return (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)

    def segment_in(self, mask: np.ndarray, start, end, n: int) -> bool:
        """Whether ``n`` evenly spaced points from ``start`` to ``end`` ((x, y) metres, both
        included) all fall in cells of the grid where ``mask`` is true.

        >>> grid = OccupancyGrid(np.zeros((10, 10), dtype=np.int8), 0.1)
        >>> free = grid.free()
        >>> free[5, 5] = False
        >>> grid.segment_in(free, (0.05, 0.55), (0.95, 0.55), 19), grid.segment_in(free, (0.05, 0.25), (0.95, 0.25), 19)
        (False, True)
        """
        start, end = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
        rc = self.world_to_cell(start + (end - start) * np.linspace(0.0, 1.0, n)[:, None])
        return bool(self.contains(rc).all() and mask[rc[:, 0], rc[:, 1]].all())

    # ------------------------------------------------------------------ classes of cells
    def free(self, threshold: int = 25) -> np.ndarray:
        """Cells known and below ``threshold`` percent occupancy (unknown is not free)."""
        return (self.data >= 0) & (self.data < threshold)

    def occupied(self, threshold: int = 65) -> np.ndarray:
        return self.data >= threshold

    def unknown(self) -> np.ndarray:
        return self.data < 0

    def copy(self) -> "OccupancyGrid":
        return OccupancyGrid(self.data.copy(), self.resolution, self.origin)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OccupancyGrid):
            return NotImplemented
        return (
            self.resolution == other.resolution
            and self.origin == other.origin
            and np.array_equal(self.data, other.data)
        )

    def __repr__(self) -> str:
        h, w = self.shape
        known = float((self.data >= 0).mean())
        return (
            f"<OccupancyGrid {w} x {h} cells at {self.resolution:g} m ({w * self.resolution:.1f} m x "
            f"{h * self.resolution:.1f} m), origin {self.origin}, {known:.0%} known>"
        )

    # ------------------------------------------------------------------ ROS messages
    @classmethod
    def from_msg(cls, msg) -> "OccupancyGrid":
        """The grid of a ``nav_msgs/msg/OccupancyGrid`` shaped message (``rclpy``, ``rosbags`` or
        any object with its fields); see `chainsearch.maps.ros.grid_from_msg`.

        Parameters
        ----------
        msg : object
            With ``info`` (``resolution``, ``width``, ``height``, ``origin``) and ``data``.

        Returns
        -------
        OccupancyGrid
            The grid in the message's frame.

        Raises
        ------
        MapError
            For a message without those fields or with data that does not fit them.

        Examples
        --------
        >>> g = OccupancyGrid(np.array([[0, 100], [-1, 0]], dtype=np.int8), 0.05, (1.0, 2.0, 0.0))
        >>> OccupancyGrid.from_msg(g.to_msg()) == g
        True
        """
        from chainsearch.maps.ros import grid_from_msg

        return grid_from_msg(msg)

    def to_msg(self, *, time_s: float = 0.0, frame_id: str = "map", store=None):
        """This grid as a ``nav_msgs/msg/OccupancyGrid`` (a ``rosbags`` message, which ``rosbags``
        writes into bags); see `chainsearch.maps.ros.grid_to_msg`.

        Parameters
        ----------
        time_s : float
            The header's stamp, seconds.
        frame_id : str
            The header's frame.
        store : Typestore, optional
            The ``rosbags`` type store (default: ROS 2 Humble's).

        Returns
        -------
        nav_msgs/msg/OccupancyGrid
            Row-major ``data``, row 0 at ``info.origin``.

        Examples
        --------
        >>> msg = OccupancyGrid(np.zeros((2, 3), dtype=np.int8), 0.05).to_msg(time_s=1.5)
        >>> msg.info.width, msg.info.height, msg.header.stamp.sec, msg.header.frame_id
        (3, 2, 1, 'map')
        """
        from chainsearch.maps.ros import grid_to_msg

        return grid_to_msg(self, time_s=time_s, frame_id=frame_id, store=store)

    # ------------------------------------------------------------------ ROS map_server files
    @classmethod
    def from_ros(cls, yaml_path: str | os.PathLike) -> "OccupancyGrid":
        """Read a ROS map_server map: a YAML file and the image it names (PGM, PNG, ...).

        Follows map_server's rules for every image kind it reads (1-bit, 8- and 16-bit grey,
        RGB, RGBA, palette): each pixel's shade is its value over the largest its depth holds
        (colour: the mean of the colour channels), ``occ = 1 - shade`` (``negate``: ``occ = shade``); ``trinary`` gives
        100 above ``occupied_thresh``, 0 below ``free_thresh``, else -1; ``scale`` gives
        ``1 + 98 * (occ - free) / (occupied - free)`` in between (-1 where a pixel is not
        opaque); ``raw`` takes ``255 * shade`` as the cell value (-1 above 100). The image's top
        row becomes the map's last row.

        Raises
        ------
        FormatError
            On a missing or malformed file or field; the message names the file and the field.
        """
        from PIL import Image

        path = Path(yaml_path)
        meta = read_document(path, "map file", yaml=True)
        if not isinstance(meta, dict):
            raise FormatError(f"{path}: expected a mapping of map fields, got {type(meta).__name__}")

        def field(name, default=None, required=False):
            if name not in meta:
                if required:
                    raise FormatError(f"{path}: missing field {name!r}")
                return default
            return meta[name]

        image = field("image", required=True)
        if not isinstance(image, str) or not image:
            raise FormatError(f"{path}: field 'image': expected a file name, got {image!r}")
        resolution = field("resolution", required=True)
        if isinstance(resolution, bool) or not isinstance(resolution, (int, float)):
            raise FormatError(f"{path}: field 'resolution': expected a number of metres per cell, got "
                              f"{meta.get('resolution')!r}")
        if not (math.isfinite(resolution) and RESOLUTIONS[0] <= resolution <= RESOLUTIONS[1]):
            raise FormatError(f"{path}: field 'resolution': expected metres per cell from {RESOLUTIONS[0]:g} to "
                              f"{RESOLUTIONS[1]:g}, got {resolution}")
        resolution = float(resolution)
        origin = field("origin", required=True)
        if not isinstance(origin, (list, tuple)) or len(origin) != 3:
            raise FormatError(f"{path}: field 'origin': expected [x, y, yaw], got {origin!r}")
        try:
            origin = tuple(float(v) for v in origin)
        except (TypeError, ValueError):
            raise FormatError(f"{path}: field 'origin': expected numbers, got {meta['origin']!r}") from None
        negate = field("negate", 0)
        if negate not in (0, 1, True, False):
            raise FormatError(f"{path}: field 'negate': expected 0 or 1, got {negate!r}")
        mode = field("mode", "trinary")
        if mode not in _MODES:
            raise FormatError(f"{path}: field 'mode': expected one of {list(_MODES)}, got {mode!r}")
        try:
            occ_th = float(field("occupied_thresh", 0.65))
            free_th = float(field("free_thresh", 0.196))
        except (TypeError, ValueError):
            raise FormatError(f"{path}: fields 'occupied_thresh' and 'free_thresh' must be numbers") from None
        if not 0 <= free_th < occ_th <= 1:
            raise FormatError(
                f"{path}: fields 'free_thresh' and 'occupied_thresh': expected 0 <= free < occupied <= 1, "
                f"got {free_th} and {occ_th}"
            )
        img_path = (path.parent / image) if not os.path.isabs(image) else Path(image)
        try:
            with Image.open(img_path) as im:
                im.load()
                shade, alpha = _shade(im)
        except FileNotFoundError:
            raise FormatError(f"{path}: field 'image': no such file {img_path.name!r}") from None
        except FormatError as exc:
            raise FormatError(f"{path}: field 'image': {img_path.name!r}: {exc}") from None
        except Exception as exc:  # PIL's UnidentifiedImageError and friends
            raise FormatError(f"{path}: field 'image': cannot read {img_path.name!r} ({exc})") from None
        if mode == "raw":
            data = np.rint((1.0 - shade if negate else shade) * 255.0).astype(np.int16)
            data = np.where(data > 100, -1, data)
        else:
            occ = shade if negate else 1.0 - shade
            data = np.full(shade.shape, UNKNOWN, dtype=np.int16)
            data[occ > occ_th] = OCCUPIED
            data[occ < free_th] = FREE
            if mode == "scale":
                mid = (occ <= occ_th) & (occ >= free_th) & (alpha >= 1.0)
                data[mid] = np.rint(1 + 98 * (occ[mid] - free_th) / (occ_th - free_th)).astype(np.int16)
        return cls(np.flipud(data).astype(np.int8), resolution, origin)

    def to_ros(self, yaml_path: str | os.PathLike, *, image: str | None = None, mode: str = "trinary") -> Path:
        """Write a ROS map_server YAML file and its image (PGM unless ``image`` names a PNG).

        ``trinary`` writes map_saver's values (0 occupied, 254 free, 205 unknown) and reads back
        exactly for grids of -1 / 0 / 100; ``raw`` writes cell values as pixels (unknown as 255)
        and reads back exactly for every grid. Both files are written atomically.

        Raises
        ------
        MapError
            On an unknown mode, or a trinary write of a grid with values other than -1, 0, 100.
        """
        from PIL import Image

        if mode not in ("trinary", "raw"):
            raise MapError(f"to_ros mode: expected 'trinary' or 'raw', got {mode!r}")
        path = Path(yaml_path)
        image = image or (path.stem + ".pgm")
        d = np.flipud(self.data)
        if mode == "trinary":
            if not np.isin(self.data, [UNKNOWN, FREE, OCCUPIED]).all():
                raise MapError("to_ros: a trinary map holds only -1, 0 and 100; use mode='raw' for probabilities")
            pixels = np.full(d.shape, 205, dtype=np.uint8)
            pixels[d == FREE] = 254
            pixels[d == OCCUPIED] = 0
        else:
            pixels = np.where(d < 0, 255, d).astype(np.uint8)
        fmt = "PNG" if image.lower().endswith(".png") else "PPM"
        buf = io.BytesIO()
        Image.fromarray(pixels, mode="L").save(buf, format=fmt)
        atomic_write_bytes(path.parent / image, buf.getvalue())
        ox, oy, yaw = self.origin
        text = (
            f"image: {image}\n"
            f"resolution: {self.resolution!r}\n"
            f"origin: [{ox!r}, {oy!r}, {yaw!r}]\n"
            "negate: 0\n"
            "occupied_thresh: 0.65\n"
            "free_thresh: 0.196\n"
            f"mode: {mode}\n"
        )
        return atomic_write_text(path, text)
