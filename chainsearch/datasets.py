"""The shipped data, by name: houses and floors, labelled pairs, the houses' and the floors'
parameters, example models and the real map.

Everything the tutorials, the command line and the experiments read comes from here: the 60
evaluation and 20 training houses, the labelled image pairs, the default search parameters, the
example model, the commonsense placement table, and two real SLAM maps with their object lists
(the AWS RoboMaker small house and bookstore, MIT-0). Nothing depends on the working directory.

Examples
--------
>>> import chainsearch as cs
>>> cs.datasets.house_names("eval")[:3]
['eval-s0-00', 'eval-s0-01', 'eval-s0-02']
>>> house = cs.datasets.house("eval-s0-00")
>>> house.name, len(house.rooms)
('eval-s0-00', 7)
>>> cs.datasets.path("params", "default.json").name
'default.json'
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING

from chainsearch._datasets import dataset_path, datasets_dir
from chainsearch.exceptions import DataError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from chainsearch.learning import SearchParameters
    from chainsearch.maps import OccupancyGrid
    from chainsearch.model import ChainGraph
    from chainsearch.world import House

__all__ = [
    "root",
    "path",
    "house_names",
    "house",
    "houses",
    "pairs",
    "default_parameters",
    "floor_parameters",
    "model",
    "commonsense",
    "aws_small_house_map",
    "aws_small_house_objects",
    "aws_small_house",
    "AWS_SMALL_HOUSE_CATEGORIES",
    "AWS_SMALL_HOUSE_ROOMS",
    "aws_bookstore_map",
    "aws_bookstore_objects",
    "aws_bookstore",
    "AWS_BOOKSTORE_CATEGORIES",
    "AWS_BOOKSTORE_ROOMS",
    "AWS_BOOKSTORE_LEFT_OUT",
    "real_house",
    "REAL_HOUSES",
]

#: Where each kind of shipped house is kept, under the data folder.
_HOUSE_FOLDERS = {"eval": ("houses", "eval"), "train": ("houses", "train"),
                  "eval-floors": ("floors", "eval"), "train-floors": ("floors", "train")}
HOUSE_KINDS = tuple(_HOUSE_FOLDERS)
PAIR_FILES = {"training": "training-pairs.csv", "floors": "floor-pairs.csv", "example": "example-pairs.csv"}

#: The AWS small house's model names that are object categories of the default parameters.
AWS_SMALL_HOUSE_CATEGORIES = {
    "Bed_01": "bed", "SofaC_01": "sofa", "Refrigerator_01": "refrigerator",
    "NightStand_01": "nightstand", "Wardrobe_01": "wardrobe", "TVCabinet_01": "tv stand",
    "ReadingDesk_01": "desk", "Vase_01": "vase", "KitchenTable_01": "dining table",
    "KitchenCabinet_01": "counter", "Tableware_01": "plate",
}
#: Its two rooms as (category, polygon in metres in the map frame): the map has no room labels.
AWS_SMALL_HOUSE_ROOMS = [
    ("living room", [(-9.5, -5.5), (0.0, -5.5), (0.0, 5.5), (-9.5, 5.5)]),
    ("kitchen", [(0.0, -5.5), (9.5, -5.5), (9.5, 5.5), (0.0, 5.5)]),
]

#: The AWS bookstore's model names that are object categories of the default parameters. The
#: catalogue is of homes: a shop's bookshelves, desks (the information desk among them), books and
#: its one computer (a laptop, the catalogue's only computer) have a category; its chairs, tablets
#: and their holders, cubes, bicycle and wall clock have none, and are left out as its lights and
#: walls are.
AWS_BOOKSTORE_CATEGORIES = {
    "BookshelfA_01": "bookshelf", "BookshelfB_01": "bookshelf", "BookshelfC_01": "bookshelf",
    "DeskA_01": "desk", "DeskB_01": "desk", "InfoDesk_01": "desk", "Computer_01": "laptop",
    "BookD_01": "book", "BookE_01": "book", "BookF_01": "book",
}
#: Its one room, the shop floor, as (category, polygon): a room of books, bookshelves, desks and a
#: computer is what the catalogue calls a study. The polygon leaves out the unmapped corner behind
#: the information desk.
AWS_BOOKSTORE_ROOMS = [
    ("study", [(-7.9, -7.1), (7.6, -7.1), (7.6, 2.3), (2.5, 2.3), (2.5, 7.4), (-7.9, 7.4)]),
]
#: Categorised rows of the bookstore's world file that its house leaves out, and why.
AWS_BOOKSTORE_LEFT_OUT = {
    "BookE_01_009": "the world file puts it 343583 m up",
    **{name: "a bookshelf against the wall, which the map draws as wall: no free pose sees it"
       for name in ("BookshelfB_01_001", "BookshelfB_01_006", "BookshelfB_01_007", "BookshelfB_01_008")},
}


def root() -> Path:
    """The folder that holds the shipped data.

    Returns
    -------
    pathlib.Path
        Inside the installed package (``chainsearch/_data``) for a wheel; the repository's
        ``datasets/`` in a source checkout. A wheel carries every file but the training pairs
        (``datasets/README.md`` says which and why).

    Raises
    ------
    DataError
        If the data is missing (an installation that lost it).

    Examples
    --------
    >>> import chainsearch as cs
    >>> sorted(p.name for p in cs.datasets.root().iterdir() if p.is_dir())
    ['commonsense', 'floors', 'houses', 'models', 'pairs', 'params', 'real']
    """
    return datasets_dir()


def path(*parts: str) -> Path:
    """The path of one shipped file or folder.

    Parameters
    ----------
    *parts : str
        Its path under the data folder, one part per argument.

    Returns
    -------
    pathlib.Path
        An absolute path that exists.

    Raises
    ------
    DataError
        If there is no such file or folder.

    Examples
    --------
    >>> import chainsearch as cs
    >>> cs.datasets.path("models", "two-viewpoints.yaml").suffix
    '.yaml'
    """
    return dataset_path(*parts)


def _kind(kind: str) -> str:
    if kind not in HOUSE_KINDS:
        raise DataError(f"house kind: expected one of {', '.join(map(repr, HOUSE_KINDS))}, got {kind!r}")
    return kind


def house_names(kind: str = "eval") -> list[str]:
    """Names of the shipped houses of one kind, sorted.

    Parameters
    ----------
    kind : {"eval", "train", "eval-floors", "train-floors"}
        The 60 evaluation houses (5 structures x 12 arrangements), the 20 training houses, or
        the large floors ([`generate_floor`][chainsearch.world.generate_floor]): 10 for evaluation (576 to
        1,000 m²), 6 for training.

    Returns
    -------
    list of str
        Names such as ``"eval-s3-05"`` (structure 3, arrangement 5) or ``"eval-floor-02"``.

    Raises
    ------
    DataError
        For another kind.

    Examples
    --------
    >>> import chainsearch as cs
    >>> len(cs.datasets.house_names("eval")), len(cs.datasets.house_names("train"))
    (60, 20)
    >>> cs.datasets.house_names("eval-floors")[:2]
    ['eval-floor-00', 'eval-floor-01']
    """
    return sorted(p.stem for p in path(*_HOUSE_FOLDERS[_kind(kind)]).glob("*.json"))


def house(name: str) -> "House":
    """One shipped house, by name.

    Parameters
    ----------
    name : str
        An evaluation or training house's name, as listed by [`house_names`][chainsearch.datasets.house_names].

    Returns
    -------
    chainsearch.world.House
        The house, ready for ``cs.search.run_trial``.

    Raises
    ------
    DataError
        If no shipped house has that name.

    Examples
    --------
    >>> import chainsearch as cs
    >>> cs.datasets.house("train-s1-03").name
    'train-s1-03'
    """
    from chainsearch.world import House

    for kind in HOUSE_KINDS:
        spec = root().joinpath(*_HOUSE_FOLDERS[kind], f"{name}.json")
        if spec.exists():
            return House.load(spec)
    raise DataError(f"house {name!r}: not a shipped house (names look like 'eval-s0-00', "
                    f"'train-s0-00' or 'eval-floor-00'; see cs.datasets.house_names())")


def houses(kind: str = "eval") -> list["House"]:
    """All shipped houses of one kind.

    Parameters
    ----------
    kind : {"eval", "train", "eval-floors", "train-floors"}
        Evaluation or training houses, or floors ([`house_names`][chainsearch.datasets.house_names]).

    Returns
    -------
    list of chainsearch.world.House
        In the order of [`house_names`][chainsearch.datasets.house_names].

    Raises
    ------
    DataError
        For another kind.

    Examples
    --------
    >>> import chainsearch as cs
    >>> [h.name for h in cs.datasets.houses("train")][:2]
    ['train-s0-00', 'train-s0-01']
    """
    return [house(name) for name in house_names(kind)]


def pairs(name: str = "training") -> "pd.DataFrame":
    """Shipped labelled image pairs (the schema of ``docs/reference/labelled-pairs.md``).

    Parameters
    ----------
    name : {"training", "floors", "example"}
        ``"training"``: 6,000 pairs collected in the training houses, from which the default
        parameters are fitted; ``"floors"``: 1,000 pairs in each training floor (with the
        training pairs, the floors' parameters); ``"example"``: 150 pairs from a small synthetic
        model. An installed wheel carries the example pairs only; the training and floor pairs,
        which the shipped parameters were fitted on, are kept in the source repository.

    Returns
    -------
    pandas.DataFrame
        One row per image, validated.

    Raises
    ------
    DataError
        For another name, or for the training or floor pairs in an installed wheel (saying where
        they are kept).

    Examples
    --------
    >>> import chainsearch as cs
    >>> df = cs.datasets.pairs("example")
    >>> df["pair"].nunique()
    150
    """
    from chainsearch.learning import read_pairs

    if name not in PAIR_FILES:
        raise DataError(f"pairs: expected one of {', '.join(map(repr, PAIR_FILES))}, got {name!r}")
    return read_pairs(path("pairs", PAIR_FILES[name]))


def default_parameters() -> "SearchParameters":
    """The default search parameters, fitted on the training pairs.

    Returns
    -------
    chainsearch.SearchParameters
        Room prior, room-pair table, object-given-room and detector tables.

    Examples
    --------
    >>> import chainsearch as cs
    >>> params = cs.datasets.default_parameters()
    >>> "bathroom" in params.rooms
    True
    """
    from chainsearch.learning import SearchParameters

    return SearchParameters.load(path("params", "default.json"))


def floor_parameters() -> "SearchParameters":
    """The search parameters of the large floors: the eight rooms of
    `FLOOR_ROOMS` (the houses' seven and the corridor), fitted on the
    training houses' pairs and the training floors' together (``python training/fit.py --floors``).

    Returns
    -------
    chainsearch.SearchParameters

    Examples
    --------
    >>> import chainsearch as cs
    >>> cs.datasets.floor_parameters().rooms[-1]
    'corridor'
    """
    from chainsearch.learning import SearchParameters

    return SearchParameters.load(path("params", "floors.json"))


def model(name: str = "two-viewpoints") -> "ChainGraph":
    """A shipped example model document, loaded.

    Parameters
    ----------
    name : str
        The file's name under ``datasets/models/`` without its suffix.

    Returns
    -------
    chainsearch.ChainGraph
        The validated model.

    Raises
    ------
    DataError
        If there is no such model.

    Examples
    --------
    >>> import chainsearch as cs
    >>> sorted(cs.datasets.model().variables)[:3]
    ['E[mug,1]', 'E[mug,2]', 'E[toothbrush,1]']
    """
    from chainsearch.model import load_model

    for suffix in (".yaml", ".json"):
        file = root() / "models" / f"{name}{suffix}"
        if file.exists():
            return load_model(file)
    shipped = sorted(p.stem for p in (root() / "models").iterdir())
    raise DataError(f"model {name!r}: not a shipped model (shipped: {', '.join(shipped)})")


def commonsense() -> "pd.DataFrame":
    """The commonsense placement table: per object category, its kind, size and room weights.

    Returns
    -------
    pandas.DataFrame
        One row per object category: ``category``, ``kind`` (furniture or small object), its
        size in metres, and a placement weight per room category.

    Examples
    --------
    >>> import chainsearch as cs
    >>> table = cs.datasets.commonsense()
    >>> len(table), "toothbrush" in set(table["category"])
    (40, True)
    """
    from chainsearch.world.generate import object_table

    return object_table().copy()


def aws_small_house_map() -> "OccupancyGrid":
    """The SLAM occupancy map of the AWS RoboMaker small house (5 cm cells).

    Returns
    -------
    chainsearch.OccupancyGrid
        Read from the shipped ROS map_server files (``real/aws-small-house/map.yaml``).

    Examples
    --------
    >>> import chainsearch as cs
    >>> grid = cs.datasets.aws_small_house_map()
    >>> grid.data.shape, grid.resolution
    ((500, 500), 0.05)
    """
    from chainsearch.maps import OccupancyGrid

    return OccupancyGrid.from_ros(path("real", "aws-small-house", "map.yaml"))


def aws_small_house_objects() -> "pd.DataFrame":
    """The AWS small house's model instances, as listed by its world file.

    Returns
    -------
    pandas.DataFrame
        Columns ``name, model, x, y, z, yaw`` (metres and radians in the map frame), and
        ``category``: the parameters' object category for the models of
        `AWS_SMALL_HOUSE_CATEGORIES`, empty for walls, lights and the rest.

    Examples
    --------
    >>> import chainsearch as cs
    >>> objects = cs.datasets.aws_small_house_objects()
    >>> len(objects), sorted(objects["category"].unique())[:3]
    (87, ['', 'bed', 'counter'])
    """
    import pandas as pd

    table = pd.read_csv(path("real", "aws-small-house", "objects.csv"))
    return table.assign(category=table["model"].map(AWS_SMALL_HOUSE_CATEGORIES).fillna(""))


def aws_small_house() -> "House":
    """A searchable house made from the real map: its walls from the grid, its objects placed.

    The map has no room labels, so `AWS_SMALL_HOUSE_ROOMS` splits it in two; the objects
    are the categorised rows of [`aws_small_house_objects`][chainsearch.datasets.aws_small_house_objects].

    Returns
    -------
    chainsearch.world.House
        Made with ``House.from_ros_map`` (once a session: each call returns a new copy).

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.datasets.aws_small_house()
    >>> house.name, sorted({r.category for r in house.rooms})
    ('aws-small-house', ['kitchen', 'living room'])
    """
    return real_house("aws-small-house")


def aws_bookstore_map() -> "OccupancyGrid":
    """The SLAM occupancy map of the AWS RoboMaker bookstore (5 cm cells), made by a TurtleBot3.

    Returns
    -------
    chainsearch.OccupancyGrid
        Read from the shipped ROS map_server files (``real/aws-bookstore/map.yaml``).

    Examples
    --------
    >>> import chainsearch as cs
    >>> grid = cs.datasets.aws_bookstore_map()
    >>> grid.data.shape, grid.resolution
    ((384, 384), 0.05)
    """
    from chainsearch.maps import OccupancyGrid

    return OccupancyGrid.from_ros(path("real", "aws-bookstore", "map.yaml"))


def aws_bookstore_objects() -> "pd.DataFrame":
    """The AWS bookstore's model instances, as listed by its world file.

    Returns
    -------
    pandas.DataFrame
        Columns ``name, model, x, y, z, yaw`` (metres and radians in the map frame), and
        ``category``: the parameters' object category for the models of
        `AWS_BOOKSTORE_CATEGORIES`, empty for the rest.

    Examples
    --------
    >>> import chainsearch as cs
    >>> objects = cs.datasets.aws_bookstore_objects()
    >>> len(objects), objects["category"].value_counts().to_dict()
    (139, {'': 75, 'book': 39, 'bookshelf': 16, 'desk': 8, 'laptop': 1})
    """
    import pandas as pd

    table = pd.read_csv(path("real", "aws-bookstore", "objects.csv"))
    return table.assign(category=table["model"].map(AWS_BOOKSTORE_CATEGORIES).fillna(""))


def aws_bookstore() -> "House":
    """A searchable house made from the bookstore's real map: one room, the shop floor.

    Its objects are the categorised rows of
    [`aws_bookstore_objects`][chainsearch.datasets.aws_bookstore_objects] but those of
    `AWS_BOOKSTORE_LEFT_OUT`; `AWS_BOOKSTORE_ROOMS` is its room.

    Returns
    -------
    chainsearch.world.House
        Made with ``House.from_ros_map`` (once a session: each call returns a new copy).

    Examples
    --------
    >>> import chainsearch as cs
    >>> shop = cs.datasets.aws_bookstore()
    >>> shop.name, [r.category for r in shop.rooms], len(shop.objects_of("bookshelf"))
    ('aws-bookstore', ['study'], 12)
    """
    return real_house("aws-bookstore")


#: The houses made from the shipped real maps, by name: (data folder, rows, rooms, rows left out).
REAL_HOUSES = {
    "aws-small-house": ("aws-small-house", aws_small_house_objects, AWS_SMALL_HOUSE_ROOMS, {}),
    "aws-bookstore": ("aws-bookstore", aws_bookstore_objects, AWS_BOOKSTORE_ROOMS, AWS_BOOKSTORE_LEFT_OUT),
}


def real_house(name: str) -> "House":
    """The house made from a shipped real map, by name (one of `REAL_HOUSES`).

    Built once a session (the visibility check of every listed object takes seconds); each call
    returns a new copy, so changing one changes no other.

    Parameters
    ----------
    name : str
        ``"aws-small-house"`` or ``"aws-bookstore"``.

    Returns
    -------
    chainsearch.world.House

    Raises
    ------
    DataError
        If there is no such real house.

    Examples
    --------
    >>> import chainsearch as cs
    >>> cs.datasets.real_house("aws-bookstore") == cs.datasets.aws_bookstore()
    True
    """
    from chainsearch.world import House

    if name not in REAL_HOUSES:
        raise DataError(f"real house {name!r}: not a shipped real map (shipped: {', '.join(REAL_HOUSES)})")
    return House.from_dict(_real_house_doc(name), source=f"real house {name!r}")


@functools.lru_cache(maxsize=None)
def _real_house_doc(name: str) -> dict:
    """The house of a shipped real map, as its spec document (built once)."""
    from chainsearch.world import House

    folder, rows, rooms, left_out = REAL_HOUSES[name]
    objects = rows()
    objects = objects[(objects["category"] != "") & ~objects["name"].isin(list(left_out))]
    house = House.from_ros_map(path("real", folder, "map.yaml"), rooms=rooms, objects=objects, name=name)
    return house.to_dict()
