"""The search picture explains every mark, and tells true sightings from false reports."""

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

import chainsearch as cs
from chainsearch.search.plot import plot_trial
from chainsearch.world.plot import plot_house


def legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_true_place_sightings_and_false_reports_are_in_the_legend():
    house = cs.datasets.house("eval-s1-00")
    r = cs.search.run_trial(house, target="bed", start=(2.0, 2.0, 0.0), method="coverage", seed=0)
    seen = [p for p, cats in r.detections if "bed" in cats]
    assert seen
    # a frame from the start pose, facing away from any bed, that named the bed: a false report
    r.detections.append(((2.0, 2.0, 3.14159), frozenset({"bed"})))
    fig = plot_trial(house, r)
    left, right = fig.axes
    texts = legend_texts(left)
    for mark in ("path", "start", "end", "bed: where it is", "bed seen", "bed reported falsely", "furniture",
                 "small object", "door"):
        assert mark in texts, mark
    assert "bed reported falsely" in legend_texts(right)
    # the false report is drawn where that frame was taken
    false = next(c for c in left.collections if c.get_label() == "bed reported falsely")
    assert [2.0, 2.0] in false.get_offsets().tolist()
    stars = next(c for c in left.collections if c.get_label() == "bed seen")
    assert [2.0, 2.0] not in stars.get_offsets().tolist()


def test_room_labels_fit_narrow_rooms():
    house = cs.datasets.house("eval-s1-00")
    ax = plot_house(house)
    renderer = ax.figure.canvas.get_renderer()
    to_data = ax.transData.inverted()
    labels = {t.get_text().replace("\n", " "): t for t in ax.texts}
    for room in house.rooms:
        t = labels[room.category]
        (a, b), (c, d) = to_data.transform(t.get_window_extent(renderer).get_points())
        x0, y0, x1, y1 = room.shape.bounds
        # inside its own room: labels of neighbouring rooms cannot touch
        assert x0 <= min(a, c) and max(a, c) <= x1 and y0 <= min(b, d) and max(b, d) <= y1, room.category
    assert "\n" in labels["dressing room"].get_text()   # 1.2 m wide: one word per line


def test_the_searchers_picture_shows_its_own_track_and_probabilities(tmp_path):
    import numpy as np

    import chainsearch as cs

    d = np.zeros((60, 80), dtype=np.int8)
    d[[0, -1], :] = d[:, [0, -1]] = 100
    grid = cs.OccupancyGrid(d, 0.05)
    s = cs.search.Searcher(target="mug", seed=0, options={"n_samples": 20})
    with pytest.raises(cs.SearchError, match="no frame yet"):
        cs.search.plot_searcher(s)
    pose = (1.0, 1.5, 0.0)
    for t in range(3):
        pose = s.update(grid, pose, {"sofa"}, time_s=float(t)).goal
    fig = cs.search.plot_searcher(s, path=tmp_path / "s.png")
    ax = fig.axes[0]
    track = next(line for line in ax.lines if line.get_label() == "track")
    np.testing.assert_allclose(track.get_xydata(), s.state().track)
    dots = [c for c in ax.collections if c.get_array() is not None and len(c.get_array()) == len(s.last.probability)]
    np.testing.assert_allclose(dots[0].get_array(), s.last.probability)
    assert (tmp_path / "s.png").stat().st_size > 5000
