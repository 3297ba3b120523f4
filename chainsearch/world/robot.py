"""The robot: a pose, motion along node-map paths with its time cost, and optional odometry noise."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from chainsearch._utils import check_random_state

__all__ = ["Robot", "SPEEDS"]

#: (linear m/s, angular rad/s): the paper's example and its real robot.
SPEEDS = {"simulation": (1.0, math.radians(45)), "real": (0.15, math.radians(20))}


def _turn(a: float, b: float) -> float:
    return abs((b - a + math.pi) % (2 * math.pi) - math.pi)


#: Metres between the points of a path checked for contact (the map's cell size).
CONTACT_STEP = 0.05
#: Seconds a stop at contact costs (halting, and the controller's recovery).
STOP_S = 1.0


def _samples(pts: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``step`` metres along the polyline ``pts`` ((k, 2), both ends and every corner
    included), and for each the number of the polyline's corners after the first it has passed."""
    out, upto = [pts[0]], [0]
    for i in range(1, len(pts)):
        a, b = pts[i - 1], pts[i]
        n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        out.extend(a + (b - a) * t)
        upto.extend([i - 1] * (n - 1) + [i])
    return np.array(out), np.array(upto)


def move_time(pose, waypoints, yaw: float, *, linear_speed: float, angular_speed: float) -> tuple[float, float]:
    """(seconds, metres) to drive from ``pose`` through ``waypoints`` ((k, 2) metres) and end
    facing ``yaw``: the path length at ``linear_speed`` plus the heading change at
    ``angular_speed`` (the paper's motion model; [`Robot.move_time`][chainsearch.world.Robot.move_time] and the
    oracle's plans).

    >>> move_time((1.0, 2.5, 0.0), [(3.0, 2.5)], math.radians(45), linear_speed=1.0, angular_speed=math.radians(45))
    (3.0, 2.0)
    """
    pts = np.vstack([np.asarray(pose[:2], dtype=float)[None], np.asarray(waypoints, dtype=float).reshape(-1, 2)])
    length = float(np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)).sum())
    return length / linear_speed + _turn(pose[2], yaw) / angular_speed, length


@dataclass
class Robot:
    """A differential-drive robot in the plane.

    Parameters
    ----------
    pose : (x, y, yaw)
        The start pose, metres and radians.
    linear_speed, angular_speed : float
        m/s and rad/s (defaults: the paper's 1 m/s and 45 deg/s; ``Robot.real(...)`` for 0.15 m/s
        and 20 deg/s).
    odometry_noise : float
        Standard deviation (metres) of the position error after each move (the paper: 0.05).
    seed : int, Generator or None
        For the odometry noise.
    time_s, path_length_m : float
        The clock and the distance driven so far (0 at the start).
    stops : int
        Moves cut short at contact with an obstacle so far (see ``move``'s ``contact``).
    trajectory : list of (x, y, yaw)
        The poses so far; set from ``pose``.

    Examples
    --------
    The paper's motion model: 45 degrees and 2 m at 45 deg/s and 1 m/s take 3 s.

    >>> import math
    >>> from chainsearch.world import Robot
    >>> robot = Robot((1.0, 2.5, 0.0))
    >>> robot.move([(3.0, 2.5)], math.radians(45))
    3.0
    >>> robot.time_s, robot.path_length_m, len(robot.trajectory)
    (3.0, 2.0, 2)
    """

    pose: tuple[float, float, float]
    linear_speed: float = 1.0
    angular_speed: float = math.radians(45)
    odometry_noise: float = 0.0
    seed: object = None
    time_s: float = 0.0
    path_length_m: float = 0.0
    trajectory: list = field(default_factory=list)
    stops: int = 0

    def __post_init__(self) -> None:
        self.stopped = False
        self._rng = check_random_state(self.seed)
        self.pose = tuple(float(v) for v in self.pose)
        self.trajectory = [self.pose]
        self.contact = None

    @classmethod
    def real(cls, pose, **kw) -> "Robot":
        lin, ang = SPEEDS["real"]
        return cls(pose, linear_speed=lin, angular_speed=ang, **kw)

    def move_time(self, waypoints, yaw: float) -> tuple[float, float]:
        """(seconds, metres) to drive through ``waypoints`` ((k, 2) metres) and end facing ``yaw``.

        As in the paper, the path length at the linear speed plus the heading change at the
        angular speed.
        """
        return move_time(self.pose, waypoints, yaw, linear_speed=self.linear_speed, angular_speed=self.angular_speed)

    def move(self, waypoints, yaw: float, *, is_free=None, contact=None) -> float:
        """Drive through ``waypoints`` to face ``yaw``; returns the seconds it took.

        With odometry noise the pose reached is off by a Gaussian error, unless ``is_free``
        (a callable on (x, y)) rejects that position, in which case the planned one is kept.
        With ``contact`` (a callable on (k, 2) points, the first where the robot stands,
        returning the index of the first it cannot reach along them without touching an
        obstacle, or -1: [`first_contact`][chainsearch.world.first_contact]), the path is
        followed in steps of ``CONTACT_STEP`` metres and the robot stops at the last one it
        reaches, facing as it was: ``stopped`` tells (the move ends there, with no turn and no
        odometry noise).
        """
        pts = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        self.stopped = False
        if contact is not None and len(pts):
            samples, upto = _samples(np.vstack([np.asarray(self.pose[:2])[None], pts]), CONTACT_STEP)
            k = contact(samples) - 1
            if k >= 0:
                self.stopped = True
                self.stops += 1
                self.contact = (tuple(samples[k]), tuple(samples[k + 1]))  # last clear, first touching
                # drive the waypoints passed, then to the last clear sample (or stay)
                reached = [tuple(p) for p in pts[: upto[k]]] + [tuple(samples[k])]
                seconds = self._drive(np.array(reached, dtype=float).reshape(-1, 2), self.pose[2], noise=False)
                # a stop costs STOP_S: the robot halts and its controller recovers before the next
                # goal (and a robot that keeps bumping runs out of time, not of frames)
                self.time_s += STOP_S
                return seconds + STOP_S
        return self._drive(pts, yaw, noise=True, is_free=is_free)

    def _drive(self, pts: np.ndarray, yaw: float, *, noise: bool, is_free=None) -> float:
        seconds, length = self.move_time(pts, yaw)
        x, y = (pts[-1] if len(pts) else self.pose[:2])
        if noise and self.odometry_noise > 0 and length > 0:
            nx_, ny_ = np.array([x, y]) + self._rng.normal(0.0, self.odometry_noise, 2)
            if is_free is None or is_free(nx_, ny_):
                x, y = nx_, ny_
        for wx, wy in pts[:-1]:  # the trajectory follows the path, not a straight line
            self.trajectory.append((float(wx), float(wy), float(yaw)))
        self.pose = (float(x), float(y), float(yaw))
        self.time_s += seconds
        self.path_length_m += length
        self.trajectory.append(self.pose)
        return seconds

    def turn(self, yaw: float) -> float:
        """Turn in place to ``yaw``; returns the seconds it took."""
        return self.move(np.zeros((0, 2)), yaw)
