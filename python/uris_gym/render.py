"""The plan view frame of `render_mode="rgb_array"`: numpy only, no graphics library.

Seen from above, north (world x) up and east (world y) to the right, as the project's plan
view figures: the pool (water), its walls (a 1 m margin around it), the obstacles (boxes and
vertical cylinders; darker where they reach the vehicle's depth), the target's waypoints, the
camera's horizontal field of view out to its range (lighter wedge), the six horizontal sonar
beams out to their readings, the vehicle (a disc of its collision radius with a heading tick)
and the target (green while the camera sees it, red while it does not).
"""

from __future__ import annotations

import math

import numpy as np

WATER = (24, 70, 120)
WALL = (90, 90, 90)
OBSTACLE = (150, 120, 80)
OBSTACLE_AT_DEPTH = (200, 160, 60)
WAYPOINT = (110, 140, 170)
CONE = (70, 120, 160)
SONAR = (140, 200, 230)
VEHICLE = (255, 210, 0)
HEADING = (255, 255, 255)
TARGET_SEEN = (40, 220, 80)
TARGET_LOST = (230, 40, 40)

MARGIN = 1.0  # m of wall drawn around the pool


class PlanView:
    """Draws frames of one scenario at `scale` pixels per metre."""

    def __init__(self, scenario: dict, scale: float = 16.0) -> None:
        pool = scenario["pool"]
        self.x0, self.y0 = pool["min"][0] - MARGIN, pool["min"][1] - MARGIN
        self.x1, self.y1 = pool["max"][0] + MARGIN, pool["max"][1] + MARGIN
        self.scale = float(scale)
        self.width = int(round((self.y1 - self.y0) * self.scale))
        self.height = int(round((self.x1 - self.x0) * self.scale))
        # world coordinates of every pixel centre: row 0 is the north edge
        cols = self.y0 + (np.arange(self.width) + 0.5) / self.scale
        rows = self.x1 - (np.arange(self.height) + 0.5) / self.scale
        self.py, self.px = np.meshgrid(cols, rows)
        self.obstacles = scenario.get("obstacles", [])
        self.waypoints = scenario.get("target", {}).get("waypoints", [])
        self._pool = (pool["min"], pool["max"])
        (ax, ay, _), (bx, by, _) = self._pool
        self.water = (self.px >= ax) & (self.px <= bx) & (self.py >= ay) & (self.py <= by)
        self._backgrounds: dict[bool, np.ndarray] = {}

    def _mask_obstacle(self, o: dict) -> np.ndarray:
        if o["type"] == "cylinder":
            cx, cy = o["center"]
            return (self.px - cx) ** 2 + (self.py - cy) ** 2 <= o["radius"] ** 2
        (ax, ay, _), (bx, by, _) = o["min"], o["max"]
        return (self.px >= ax) & (self.px <= bx) & (self.py >= ay) & (self.py <= by)

    @staticmethod
    def _depth_range(o: dict) -> tuple[float, float]:
        if o["type"] == "cylinder":
            return o["z_min"], o["z_max"]
        return o["min"][2], o["max"][2]

    def _background(self, z: float, radius: float) -> np.ndarray:
        """Pool and obstacles; obstacles within `radius` of depth `z` are drawn brighter.
        Two versions per obstacle set are cached (by which obstacles are at depth)."""
        at_depth = tuple(
            lo - radius <= z <= hi + radius for lo, hi in map(self._depth_range, self.obstacles)
        )
        key = at_depth
        img = self._backgrounds.get(key)
        if img is None:
            img = np.empty((self.height, self.width, 3), dtype=np.uint8)
            img[:] = WALL
            img[self.water] = WATER
            for o, deep in zip(self.obstacles, at_depth):
                img[self._mask_obstacle(o)] = OBSTACLE_AT_DEPTH if deep else OBSTACLE
            for w in self.waypoints:
                self._disc(img, w[0], w[1], 0.12, WAYPOINT)
            self._backgrounds[key] = img
        return img

    def _pixel(self, x: float, y: float) -> tuple[float, float]:
        """(row, column) of world (x, y), as floats."""
        return (self.x1 - x) * self.scale, (y - self.y0) * self.scale

    def _disc(self, img: np.ndarray, x: float, y: float, r: float, color) -> None:
        row, col = self._pixel(x, y)
        rp = max(r * self.scale, 1.0)
        r0, r1 = max(int(row - rp) - 1, 0), min(int(row + rp) + 2, self.height)
        c0, c1 = max(int(col - rp) - 1, 0), min(int(col + rp) + 2, self.width)
        if r0 >= r1 or c0 >= c1:
            return
        rr, cc = np.mgrid[r0:r1, c0:c1]
        inside = (rr + 0.5 - row) ** 2 + (cc + 0.5 - col) ** 2 <= rp * rp
        img[r0:r1, c0:c1][inside] = color

    def _line(self, img: np.ndarray, x0: float, y0: float, x1: float, y1: float, color) -> None:
        r0, c0 = self._pixel(x0, y0)
        r1, c1 = self._pixel(x1, y1)
        n = int(max(abs(r1 - r0), abs(c1 - c0))) + 2
        t = np.linspace(0.0, 1.0, n)
        rows = (r0 + (r1 - r0) * t).astype(int)
        cols = (c0 + (c1 - c0) * t).astype(int)
        ok = (rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width)
        img[rows[ok], cols[ok]] = color

    def frame(
        self,
        pose: tuple[float, float, float, float],
        target: tuple[float, float, float],
        visible: bool,
        sonars,
        camera_range: float,
        camera_fov_h: float,
        radius: float,
    ) -> np.ndarray:
        """An H × W × 3 uint8 frame of the vehicle at `pose` = (x, y, z, ψ) and the target at
        world `target`; `sonars` are the six horizontal readings in the FMU's output order."""
        x, y, z, psi = pose
        img = self._background(z, radius).copy()
        # camera cone: within range and ±fov_h of the heading, blended over the background
        dx, dy = self.px - x, self.py - y
        bearing = np.arctan2(dy, dx) - psi
        bearing = (bearing + math.pi) % (2.0 * math.pi) - math.pi
        cone = (dx * dx + dy * dy <= camera_range**2) & (np.abs(bearing) <= camera_fov_h) & self.water
        img[cone] = (img[cone].astype(np.uint16) + CONE) // 2
        for reading, deg in zip(sonars, (0.0, 40.0, -40.0, 90.0, -90.0, 180.0)):
            a = psi + math.radians(deg)
            self._line(img, x, y, x + reading * math.cos(a), y + reading * math.sin(a), SONAR)
        self._disc(img, x, y, radius, VEHICLE)
        self._line(img, x, y, x + 2.0 * radius * math.cos(psi), y + 2.0 * radius * math.sin(psi), HEADING)
        self._disc(img, target[0], target[1], 0.3, TARGET_SEEN if visible else TARGET_LOST)
        return img
