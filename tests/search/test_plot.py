"""The search picture explains every mark, and tells true sightings from false reports."""

import matplotlib

matplotlib.use("Agg")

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
