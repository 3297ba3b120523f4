"""Lee's thinning of a 2-D image, pixel for pixel what ``skimage.morphology.skeletonize(image,
method="lee")`` returns, in a fraction of the time.

scikit-image runs the 3-D algorithm of Lee, Kashyap and Chu (1994) on a one-slice volume: for
each of the border directions W, E, S, N in turn it collects the foreground points that may be
deleted (not an end point, Euler invariant, simple in their 3x3x3 neighbourhood), then re-checks
them one by one in raster order and deletes those still simple; it stops after a round of the
four directions that deletes nothing. On one slice, every one of those tests depends only on the
eight neighbours in the plane, so here each is a table of the 256 neighbourhoods, filled once
from the 3-D definitions (the Euler table is [Lee94]'s, as scikit-image has it). And only a
foreground pixel with a background pixel beside it can be a border point, so each step looks at
the current border (kept in raster order) instead of the whole image. Same tests, same order:
the same skeleton (``tests/maps/test_thin.py`` checks it against scikit-image).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from chainsearch.exceptions import MapError

__all__ = ["thin_lee"]

# [Lee94]'s Euler table (column delta G_26 of its Table 2), as scikit-image fills it
_EULER_ODD = [1, -1, -1, 1, -3, -1, -1, 1, -1, 1, 1, -1, 3, 1, 1, -1, -3, -1,
              3, 1, 1, -1, 3, 1, -1, 1, 1, -1, 3, 1, 1, -1, -3, 3, -1, 1, 1,
              3, -1, 1, -1, 1, 1, -1, 3, 1, 1, -1, 1, 3, 3, 1, 5, 3, 3, 1,
              -1, 1, 1, -1, 3, 1, 1, -1, -7, -1, -1, 1, -3, -1, -1, 1, -1,
              1, 1, -1, 3, 1, 1, -1, -3, -1, 3, 1, 1, -1, 3, 1, -1, 1, 1,
              -1, 3, 1, 1, -1, -3, 3, -1, 1, 1, 3, -1, 1, -1, 1, 1, -1, 3,
              1, 1, -1, 1, 3, 3, 1, 5, 3, 3, 1, -1, 1, 1, -1, 3, 1, 1, -1]
_EULER = np.zeros(256, dtype=np.int64)
_EULER[1::2] = _EULER_ODD
# the seven neighbours of each octant of the 3x3x3 cube (indices as scikit-image numbers them:
# plane-major, then column, then row; 13 is the centre)
_OCTANTS = [[2, 1, 11, 10, 5, 4, 14], [0, 9, 3, 12, 1, 10, 4], [8, 7, 17, 16, 5, 4, 14],
            [6, 15, 7, 16, 3, 12, 4], [20, 23, 19, 22, 11, 14, 10], [18, 21, 9, 12, 19, 22, 10],
            [26, 23, 17, 14, 25, 22, 16], [24, 25, 15, 16, 21, 22, 12]]
# the eight neighbours in the plane, (row, column) offsets, in the bit order of a neighbourhood code
_RING = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)]


def _cube(code: int) -> list[int]:
    """The 3x3x3 neighbourhood (scikit-image's numbering) of a foreground pixel of one slice
    whose in-plane neighbours are the bits of ``code``."""
    cube = [0] * 27
    cube[13] = 1
    for bit, (dr, dc) in enumerate(_RING):
        if code >> bit & 1:
            cube[9 + 3 * (dc + 1) + (dr + 1)] = 1
    return cube


def _euler_invariant(cube: list[int]) -> bool:
    total = 0
    for octant in _OCTANTS:
        n = 1
        for j, idx in enumerate(octant):
            if cube[idx]:
                n |= 1 << (7 - j)
        total += int(_EULER[n])
    return total == 0


def _simple(cube: list[int]) -> bool:
    """At most one 26-connected component among the 26 neighbours (the centre left out)."""
    pts = [(i // 9, i % 9 // 3, i % 3) for i in range(27) if cube[i] and i != 13]
    seen: set = set()
    parts = 0
    for p in pts:
        if p in seen:
            continue
        parts += 1
        stack = [p]
        seen.add(p)
        while stack:
            a = stack.pop()
            for q in pts:
                if q not in seen and max(abs(q[0] - a[0]), abs(q[1] - a[1]), abs(q[2] - a[2])) == 1:
                    seen.add(q)
                    stack.append(q)
    return parts <= 1


def _tables() -> tuple[np.ndarray, np.ndarray]:
    """For each of the 256 neighbourhoods: may the pixel be a candidate (not an end point, Euler
    invariant, simple), and is it simple (the re-check)."""
    candidate = np.zeros(256, dtype=np.bool_)
    simple = np.zeros(256, dtype=np.bool_)
    for code in range(256):
        cube = _cube(code)
        simple[code] = _simple(cube)
        endpoint = sum(cube) == 2
        candidate[code] = not endpoint and _euler_invariant(cube) and simple[code]
    return candidate, simple


_CANDIDATE, _SIMPLE = _tables()


@nb.njit(cache=True, inline="always")
def _code(img, i, w):
    return (img[i - w - 1] | img[i - 1] << 1 | img[i + w - 1] << 2 | img[i - w] << 3 | img[i + w] << 4
            | img[i - w + 1] << 5 | img[i + 1] << 6 | img[i + w + 1] << 7)


@nb.njit(cache=True)
def _thin(img, w, candidate, simple):
    """Thin the padded image ``img`` (flat, uint8, rows of ``w``) in place."""
    n = img.size
    on_border = np.zeros(n, dtype=np.bool_)
    # the border in raster order (``border[:nb_]``) and the pixels that joined it since the last
    # step (``fresh[:nf]``, merged in at the next)
    border = np.empty(n, dtype=np.int64)
    merged = np.empty(n, dtype=np.int64)
    fresh = np.empty(n, dtype=np.int64)
    nb_ = 0
    nf = 0
    for i in range(w, n - w):
        if img[i] and (img[i - w] == 0 or img[i + w] == 0 or img[i - 1] == 0 or img[i + 1] == 0):
            on_border[i] = True
            border[nb_] = i
            nb_ += 1
    cand = np.empty(n, dtype=np.int64)
    # W, E, S, N in scikit-image's order: the background neighbour above, below, right, left
    offsets = np.array([-w, w, 1, -1], dtype=np.int64)
    unchanged = 0
    while unchanged < 4:
        unchanged = 0
        for d in range(4):
            # the border in raster order, without the pixels deleted since the last step
            fresh[:nf].sort()
            a = 0
            b = 0
            k = 0
            while a < nb_ or b < nf:
                if b >= nf or (a < nb_ and border[a] < fresh[b]):
                    i = border[a]
                    a += 1
                else:
                    i = fresh[b]
                    b += 1
                if img[i]:
                    merged[k] = i
                    k += 1
            border, merged = merged, border
            nb_ = k
            nf = 0
            off = offsets[d]
            nc = 0
            for j in range(nb_):
                i = border[j]
                if img[i + off] == 0 and candidate[_code(img, i, w)]:
                    cand[nc] = i
                    nc += 1
            changed = False
            for j in range(nc):
                i = cand[j]
                if simple[_code(img, i, w)]:
                    img[i] = 0
                    changed = True
                    for o in (-w, w, -1, 1):
                        q = i + o
                        if img[q] and not on_border[q]:
                            on_border[q] = True
                            fresh[nf] = q
                            nf += 1
            if not changed:
                unchanged += 1


def thin_lee(image: np.ndarray) -> np.ndarray:
    """The skeleton of a 2-D binary image by Lee's thinning: equal to
    ``skimage.morphology.skeletonize(image, method="lee")``.

    Parameters
    ----------
    image : ndarray, 2-D
        Nonzero is foreground.

    Returns
    -------
    ndarray of bool
        The thinned image, of the same shape.

    Raises
    ------
    MapError
        For an image that is not 2-D.

    Examples
    --------
    >>> import numpy as np
    >>> from skimage.morphology import skeletonize
    >>> img = np.zeros((9, 14), dtype=bool)
    >>> img[2:7, 1:13] = True
    >>> bool((thin_lee(img) == skeletonize(img, method="lee")).all()), int(thin_lee(img).sum())
    (True, 10)
    """
    image = np.asarray(image)
    if image.ndim != 2:
        raise MapError(f"thin_lee: expected a 2-D image, got an array of shape {image.shape}")
    padded = np.pad(image.astype(bool), 1).astype(np.uint8)
    h, w = padded.shape
    flat = padded.ravel()
    _thin(flat, w, _CANDIDATE, _SIMPLE)
    return flat.reshape(h, w)[1:-1, 1:-1].astype(bool)
