"""ROS messages without ROS: occupancy grids and poses to and from ``nav_msgs/msg/OccupancyGrid``
and ``geometry_msgs/msg/Pose`` (and ``PoseStamped``) shaped objects.

Reading is duck-typed: any object with the message's fields works (``rclpy`` messages, the
``rosbags`` classes, a ``SimpleNamespace``). Writing makes the ``rosbags`` classes of the ROS 2
type store (Humble by default), which ``rosbags`` serialises into bags.
"""

from __future__ import annotations

import math

import numpy as np

from chainsearch._utils import optional_module
from chainsearch.exceptions import MapError

__all__ = ["grid_from_msg", "grid_to_msg", "pose_from_msg", "pose_to_msg", "yaw_from_quaternion",
           "quaternion_from_yaw", "typestore", "stamp", "seconds"]


def typestore(distro: str = "ros2_humble"):
    """The ``rosbags`` type store of a ROS 2 distribution (its standard message classes).

    Parameters
    ----------
    distro : str
        A name of `rosbags.typesys.Stores` (``"ros2_humble"``, ``"ros2_jazzy"``, ...).

    Returns
    -------
    rosbags.typesys.store.Typestore
        Its ``types`` hold the message classes by name.

    Raises
    ------
    MapError
        For an unknown distribution.

    Examples
    --------
    >>> from chainsearch.maps.ros import typestore
    >>> "nav_msgs/msg/OccupancyGrid" in typestore().types
    True
    """
    typesys = optional_module("rosbags.typesys", extra="ros", what="ROS 2 messages")
    Stores, get_typestore = typesys.Stores, typesys.get_typestore

    try:
        return get_typestore(Stores(distro))
    except ValueError:
        raise MapError(f"distro: expected one of {[s.value for s in Stores]}, got {distro!r}") from None


def yaw_from_quaternion(q) -> float:
    """The rotation about z (radians) of quaternion ``q`` (an object with ``x, y, z, w``).

    Parameters
    ----------
    q : object
        ``geometry_msgs/msg/Quaternion`` shaped.

    Returns
    -------
    float
        Yaw in (-pi, pi].

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> round(yaw_from_quaternion(SimpleNamespace(x=0.0, y=0.0, z=0.7071068, w=0.7071068)), 6)
    1.570796
    """
    x, y, z, w = (float(getattr(q, k)) for k in "xyzw")
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """The quaternion ``(x, y, z, w)`` of a rotation by ``yaw`` radians about z.

    Parameters
    ----------
    yaw : float
        Radians.

    Returns
    -------
    (x, y, z, w)
        A unit quaternion.

    Examples
    --------
    >>> [round(v, 6) for v in quaternion_from_yaw(3.141592653589793)]
    [0.0, 0.0, 1.0, 0.0]
    """
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def stamp(time_s: float, store=None):
    """A ``builtin_interfaces/msg/Time`` of ``time_s`` seconds (whole nanoseconds).

    Parameters
    ----------
    time_s : float
        Seconds (at least 0).
    store : Typestore, optional
        The type store (default `typestore`).

    Returns
    -------
    builtin_interfaces/msg/Time
        ``sec`` and ``nanosec``.

    Examples
    --------
    >>> t = stamp(12.25)
    >>> t.sec, t.nanosec, seconds(t)
    (12, 250000000, 12.25)
    """
    store = store or typestore()
    ns = int(round(float(time_s) * 1e9))
    return store.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(t) -> float:
    """Seconds of a ``builtin_interfaces/msg/Time`` shaped ``t``.

    Parameters
    ----------
    t : object
        With ``sec`` and ``nanosec``.

    Returns
    -------
    float
        ``sec + nanosec / 1e9``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> seconds(SimpleNamespace(sec=3, nanosec=500_000_000))
    3.5
    """
    return int(t.sec) + int(t.nanosec) / 1e9


def pose_from_msg(msg) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of a ``geometry_msgs/msg/Pose`` or ``PoseStamped`` shaped ``msg``.

    Parameters
    ----------
    msg : object
        With ``position`` and ``orientation``, or a ``pose`` holding them.

    Returns
    -------
    (x, y, yaw)
        Metres and radians; the orientation's rotation about z.

    Raises
    ------
    MapError
        For an object without those fields.

    Examples
    --------
    >>> msg = pose_to_msg((1.0, 2.0, 0.5), time_s=3.0)
    >>> [round(v, 9) for v in pose_from_msg(msg)]
    [1.0, 2.0, 0.5]
    """
    pose = getattr(msg, "pose", msg)
    try:
        p, q = pose.position, pose.orientation
        return float(p.x), float(p.y), yaw_from_quaternion(q)
    except AttributeError:
        raise MapError(f"pose message: expected a geometry_msgs/msg/Pose or PoseStamped, got {type(msg).__name__}") \
            from None


def pose_to_msg(pose, *, time_s: float | None = None, frame_id: str = "map", store=None):
    """A ``geometry_msgs/msg/PoseStamped`` (with ``time_s``) or ``Pose`` (without) of ``(x, y, yaw)``.

    Parameters
    ----------
    pose : (x, y, yaw)
        Metres and radians.
    time_s : float, optional
        The stamp; None makes a plain ``Pose``.
    frame_id : str
        The header's frame.
    store : Typestore, optional
        The type store (default `typestore`).

    Returns
    -------
    geometry_msgs/msg/PoseStamped or geometry_msgs/msg/Pose
        A ``rosbags`` message.

    Examples
    --------
    >>> pose_to_msg((1.0, 2.0, 0.0)).position.x
    1.0
    """
    store = store or typestore()
    t = store.types
    x, y, yaw = (float(v) for v in pose)
    qx, qy, qz, qw = quaternion_from_yaw(yaw)
    p = t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                   orientation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw))
    if time_s is None:
        return p
    header = t["std_msgs/msg/Header"](stamp=stamp(time_s, store), frame_id=frame_id)
    return t["geometry_msgs/msg/PoseStamped"](header=header, pose=p)


def _resolution(value) -> float:
    """A float32 resolution as the shortest decimal that round-trips it (0.05, not 0.0500000007)."""
    return float(np.format_float_positional(np.float32(value), unique=True, trim="-"))


def grid_from_msg(msg):
    """An [`OccupancyGrid`][chainsearch.OccupancyGrid] from a ``nav_msgs/msg/OccupancyGrid`` shaped ``msg``.

    The cells are the message's row-major ``data`` (row 0 at the origin, as in ROS); the
    resolution, a float32 in the message, is read as the shortest decimal that gives it back.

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
        For a message without those fields, data of the wrong length, or cell values outside
        -1..100.

    Examples
    --------
    >>> import numpy as np
    >>> from chainsearch.maps import OccupancyGrid
    >>> grid = OccupancyGrid(np.array([[0, 100, -1]], dtype=np.int8), 0.05, (1.0, 2.0, 0.0))
    >>> grid_from_msg(grid_to_msg(grid)) == grid
    True
    """
    from chainsearch.maps.grid import OccupancyGrid

    try:
        info = msg.info
        w, h = int(info.width), int(info.height)
        data = np.asarray(msg.data)
        origin = info.origin
        # a message-shaped object without an orientation is taken as unrotated
        q = getattr(origin, "orientation", None)
        ox, oy, yaw = float(origin.position.x), float(origin.position.y), 0.0 if q is None else yaw_from_quaternion(q)
        res = info.resolution
    except AttributeError as exc:
        raise MapError(f"occupancy grid message: expected nav_msgs/msg/OccupancyGrid fields ({exc})") from None
    if data.size != w * h:
        raise MapError(f"occupancy grid message: expected {w} x {h} = {w * h} cells, got {data.size}")
    return OccupancyGrid(data.astype(np.int16).reshape(h, w), _resolution(res), (ox, oy, yaw))


def grid_to_msg(grid, *, time_s: float = 0.0, frame_id: str = "map", store=None):
    """A ``nav_msgs/msg/OccupancyGrid`` (a ``rosbags`` message) of ``grid``.

    Parameters
    ----------
    grid : OccupancyGrid
        The grid.
    time_s : float
        The header's stamp (and the map's load time).
    frame_id : str
        The header's frame.
    store : Typestore, optional
        The type store (default `typestore`).

    Returns
    -------
    nav_msgs/msg/OccupancyGrid
        Row-major int8 ``data``, row 0 at ``info.origin``.

    Examples
    --------
    >>> import numpy as np
    >>> from chainsearch.maps import OccupancyGrid
    >>> msg = grid_to_msg(OccupancyGrid(np.zeros((2, 3), dtype=np.int8), 0.05))
    >>> msg.info.width, msg.info.height, msg.data.dtype
    (3, 2, dtype('int8'))
    """
    store = store or typestore()
    t = store.types
    h, w = grid.shape
    meta = t["nav_msgs/msg/MapMetaData"](map_load_time=stamp(time_s, store), resolution=float(grid.resolution),
                                         width=w, height=h, origin=pose_to_msg(grid.origin, store=store))
    header = t["std_msgs/msg/Header"](stamp=stamp(time_s, store), frame_id=frame_id)
    return t["nav_msgs/msg/OccupancyGrid"](header=header, info=meta,
                                          data=np.ascontiguousarray(grid.data, dtype=np.int8).ravel())
