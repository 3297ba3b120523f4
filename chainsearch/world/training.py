"""Labelled image pairs from simulated houses, as the paper collects them (section 4).

A pair is two images from adjacent viewpoints: a random free pose, then either the next heading
(45 degrees either way) or a step of ``step`` metres forward, as the robot would move between
neighbouring viewpoints. Each image is labelled with the room category its scene shows (the room
most of its floor pixels belong to), the object categories truly in view, and what the noisy
logical camera reported.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from chainsearch._utils import atomic_write_bytes, check_random_state
from chainsearch.world.poses import is_free, sample_free_pose
from chainsearch.world.sensors import Camera, render_labels

__all__ = ["scene_room", "collect_pairs"]


def scene_room(world, labels: np.ndarray, pose) -> int:
    """The room an image shows: the room owning most of its floor pixels, else the camera's room."""
    inst = labels[labels >= 0]
    rooms = [world.instances[i].index for i in inst if world.instances[i].kind == "floor"]
    if rooms:
        return int(np.bincount(rooms).argmax())
    return world.house.room_at(pose[:2])


def _adjacent(house, pose, rng, step: float, headings: int):
    x, y, yaw = pose
    if rng.random() < 0.5:
        return (x, y, yaw + (2 * math.pi / headings) * (1 if rng.random() < 0.5 else -1))
    nx_, ny_ = x + step * math.cos(yaw), y + step * math.sin(yaw)
    if is_free(house, nx_, ny_):
        return (nx_, ny_, yaw)
    return (x, y, yaw + 2 * math.pi / headings)


def collect_pairs(
    house,
    n_pairs: int = 300,
    *,
    seed=None,
    camera: Camera | None = None,
    step: float = 1.5,
    headings: int = 8,
    image_dir: str | os.PathLike | None = None,
    image_size: tuple[int, int] = (64, 48),
    pair_offset: int = 0,
) -> pd.DataFrame:
    """``n_pairs`` labelled image pairs in ``house`` (the labelled-pair schema).

    With ``image_dir``, each image's label image is written there as a PNG (instance ids as
    colours) and its path goes in the ``image`` column.
    """
    rng = check_random_state(seed)
    cam = camera or Camera()
    truth = Camera(fov=cam.fov, range_m=cam.range_m, height=cam.height, vertical=cam.vertical,
                   false_negative=0.0, false_positive=0.0)
    world = house.world
    vocab = sorted({o.category for o in house.objects})
    rows = []
    for k in range(n_pairs):
        first = sample_free_pose(house, rng, headings=headings)
        second = _adjacent(house, first, rng, step, headings)
        for view, pose in enumerate((first, second)):
            labels = render_labels(world, pose, width=image_size[0], height=image_size[1], camera=cam)
            room = scene_room(world, labels, pose)
            seen = truth.detect(world, pose, seed=rng)
            report = cam.detect(world, pose, seed=rng, categories=vocab)
            row = {
                "pair": pair_offset + k,
                "view": view,
                "environment": house.name,
                "room": house.rooms[room].category if room >= 0 else "unknown",
                "objects": sorted(seen.visible_categories),
                "detections": sorted(report.categories),
                "x": pose[0], "y": pose[1], "yaw": pose[2],
            }
            if image_dir is not None:
                row["image"] = str(_write_label_png(labels, Path(image_dir) / f"{house.name}_{pair_offset + k}_{view}.png"))
            rows.append(row)
    return pd.DataFrame(rows)


def _write_label_png(labels: np.ndarray, path: Path) -> Path:
    import io

    from PIL import Image

    rgb = np.zeros(labels.shape + (3,), dtype=np.uint8)
    ids = labels + 1  # 0 = nothing
    rgb[..., 0] = (ids * 67) % 256
    rgb[..., 1] = (ids * 131) % 256
    rgb[..., 2] = (ids * 199) % 256
    rgb[labels < 0] = 0
    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_bytes(path, buf.getvalue())
