"""What the camera sees: a pinhole camera (no roll) and a renderer of a shot's scene to RGB pixels.

Conventions: camera heading clockwise from north and pitch (negative down) in radians, ENU metres;
image x to the right, y down, the optical axis through the image centre (W/2, H/2) in pixel
coordinates where pixel (i, j) covers [i, i+1) x [j, j+1). The scene is drawn with the painter's
algorithm: solids (boxes, cylinders as 16-sided prisms) far to near by the closest point of their
bounding boxes (axis-aligned boxes that do not intersect each other are then ordered correctly), back
faces culled, every polygon clipped at the near plane so
that what is behind the camera never reaches the image.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

NEAR = 0.1  # m, near clipping plane
# Drawn looking straight up/down the horizon line goes to infinity; keep it just off the image.
_MAX_HORIZON_PIXELS = 1e5
SKY_TOP = np.array([120, 165, 215], float)
SKY_HORIZON = np.array([205, 222, 238], float)
FAR_GROUND = np.array([150, 155, 135], np.uint8)
GROUND = (122, 145, 98)
GRID = (96, 116, 78)
GRID_STEPS = (10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)  # m, the finest giving <= 80 lines a side
POINT = (215, 48, 39)
TARGET = (255, 0, 255)
BOX_COLOURS = np.array([[198, 160, 120], [150, 160, 190], [200, 190, 150], [170, 130, 130]], float)
SUN = np.array([0.45, -0.35, 0.82]) / np.linalg.norm([0.45, -0.35, 0.82])
_BOX_FACES = np.array([[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]])
_BOX_NORMALS = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], float)
CYLINDER_SIDES = 16


@dataclass(frozen=True)
class View:
    """A camera pose: where it is and where it looks."""

    position: np.ndarray  # (3,) ENU m
    heading_rad: float  # rad, clockwise from north
    pitch_rad: float  # rad, negative down


@dataclass(frozen=True)
class Intrinsics:
    width: int  # px
    height: int  # px
    hfov: float  # rad

    @classmethod
    def for_camera(cls, hfov: float, aspect: float, width: int) -> Intrinsics:
        """Image of `width` pixels with the camera's aspect; the height rounded to even (video codecs)."""
        height = max(2, 2 * round(width / aspect / 2))
        return cls(int(width), int(height), float(hfov))

    @property
    def focal(self) -> float:
        """Focal length in pixels."""
        return self.width / 2 / math.tan(self.hfov / 2)

    @property
    def centre(self) -> tuple[float, float]:
        return self.width / 2, self.height / 2


def camera_axes(heading: float, pitch: float) -> np.ndarray:
    """Rows: the camera's right, down and forward unit vectors in ENU (no roll)."""
    sh, ch, sp, cp = math.sin(heading), math.cos(heading), math.sin(pitch), math.cos(pitch)
    forward = np.array([sh * cp, ch * cp, sp])
    right = np.array([ch, -sh, 0.0])
    down = np.cross(forward, right)
    return np.stack([right, down, forward])


def to_camera(points: np.ndarray, view: View) -> np.ndarray:
    """(..., 3) ENU points -> (..., 3) camera coordinates (x right, y down, z along the axis)."""
    return (np.asarray(points, float) - view.position) @ camera_axes(view.heading_rad, view.pitch_rad).T


def project(points: np.ndarray, view: View, intr: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """(..., 3) ENU points -> ((..., 2) pixel coordinates, (...,) depth along the axis).

    Points at or behind the camera (depth <= 0) get NaN pixel coordinates."""
    cam = to_camera(points, view)
    return _pixels(cam, intr), cam[..., 2]


def _pixels(cam: np.ndarray, intr: Intrinsics) -> np.ndarray:
    z = cam[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(z > 0, 1.0 / z, np.nan)
    cx, cy = intr.centre
    return np.stack([cx + intr.focal * cam[..., 0] * inv, cy + intr.focal * cam[..., 1] * inv], axis=-1)


def horizon_row(view: View, intr: Intrinsics) -> float:
    """Image row of the horizon (the ground plane's vanishing line; horizontal since there is no roll)."""
    row = intr.centre[1] + intr.focal * math.tan(view.pitch_rad)
    return float(np.clip(row, -_MAX_HORIZON_PIXELS, _MAX_HORIZON_PIXELS))


def clip_near(polygon_cam: np.ndarray, near: float = NEAR) -> np.ndarray:
    """Sutherland-Hodgman clip of one (K, 3) camera-space polygon to z >= near."""
    if len(polygon_cam) == 0:
        return polygon_cam
    cur = polygon_cam
    nxt = np.roll(cur, -1, axis=0)
    inside, inside_next = cur[:, 2] >= near, nxt[:, 2] >= near
    if inside.all():
        return cur
    if not inside.any():
        return cur[:0]
    # Only the crossings of edges that cross are kept; the others may divide by 0 or overflow.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = (near - cur[:, 2]) / (nxt[:, 2] - cur[:, 2])
        crossing = cur + s[:, None] * (nxt - cur)
    out = []
    for i in range(len(cur)):
        if inside[i]:
            out.append(cur[i])
        if inside[i] != inside_next[i]:
            out.append(crossing[i])
    return np.array(out)


def clip_segments_near(a: np.ndarray, b: np.ndarray, near: float = NEAR) -> tuple[np.ndarray, np.ndarray]:
    """(M, 3) camera-space segments a-b clipped to z >= near; segments wholly behind are dropped."""
    keep = (a[:, 2] >= near) | (b[:, 2] >= near)
    a, b = a[keep], b[keep]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip((near - a[:, 2]) / (b[:, 2] - a[:, 2]), 0.0, 1.0)
    cut = a + s[:, None] * (b - a)
    a = np.where((a[:, 2] < near)[:, None], cut, a)
    b = np.where((b[:, 2] < near)[:, None], cut, b)
    return a, b


@dataclass(frozen=True)
class Solid:
    """A box or a cylinder as convex faces, each with its outward normal."""

    name: str
    faces: tuple  # (V, 3) polygons
    normals: np.ndarray  # (F, 3)
    lo: np.ndarray  # its bounding box
    hi: np.ndarray
    colour: np.ndarray  # (3,) base RGB

    @classmethod
    def of(cls, obj, colour) -> Solid:
        from wyfiwyg_cli.shotfile import scene

        if obj.kind == "box":
            faces = scene.box_corners(obj)[_BOX_FACES]
            normals = np.column_stack([_BOX_NORMALS[:, :2] @ scene._axes(obj), _BOX_NORMALS[:, 2]])
        else:
            theta = 2 * np.pi * np.arange(CYLINDER_SIDES) / CYLINDER_SIDES
            ring = obj.center[:2] + obj.radius * np.column_stack([np.cos(theta), np.sin(theta)])
            lo_z, hi_z = scene.vertical_range(obj)
            bottom = np.column_stack([ring, np.full(CYLINDER_SIDES, lo_z)])
            top = np.column_stack([ring, np.full(CYLINDER_SIDES, hi_z)])
            nxt = np.roll(np.arange(CYLINDER_SIDES), -1)
            sides = np.stack([bottom, bottom[nxt], top[nxt], top], axis=1)
            mid = theta + np.pi / CYLINDER_SIDES
            faces = [*sides, top, bottom[::-1]]
            normals = np.vstack([np.column_stack([np.cos(mid), np.sin(mid), np.zeros(CYLINDER_SIDES)]),
                                 [[0, 0, 1.0], [0, 0, -1.0]]])
        points = np.vstack(list(faces))
        return cls(obj.name, tuple(faces), normals, points.min(axis=0), points.max(axis=0), colour)


@dataclass(frozen=True)
class Marker:
    name: str
    position: np.ndarray  # (3,)
    colour: tuple[int, int, int]


class SceneRenderer:
    """The shot's scene prepared once, rendered from any view (one call per frame)."""

    def __init__(self, scene, intr: Intrinsics, ground_size: float, supersample: int = 2, terrain=None,
                 ground_alt: float = 0.0):
        """`terrain` (a terrain model, with `ground_alt` the take-off point's height AMSL) replaces the
        flat ground and its grid by the model's shaded surface, and its files' ground further round it
        (the horizon, ground_mesh.HORIZON_M) where they cover it."""
        self.intr = intr
        self.meshes = ()
        if terrain is not None:
            from wyfiwyg_cli.preview.ground_mesh import GroundMesh

            self.meshes = GroundMesh.around(terrain, ground_alt, SUN)
        self.supersample = max(1, int(supersample))
        self.draw_intr = Intrinsics(intr.width * self.supersample, intr.height * self.supersample, intr.hfov)
        self.solids: list[Solid] = []
        self.points: list[Marker] = []
        for obj in scene:
            if obj.solid:
                self.solids.append(Solid.of(obj, BOX_COLOURS[len(self.solids) % len(BOX_COLOURS)]))
            elif obj.kind == "point":
                self.points.append(Marker(obj.name, np.asarray(obj.center, float), POINT))
            else:
                ground_size = float(obj.size[0])
        half = ground_size / 2
        self.ground = np.array([[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]])
        step = next((s for s in GRID_STEPS if ground_size / s <= 80), GRID_STEPS[-1])
        ticks = np.arange(-math.floor(half / step), math.floor(half / step) + 1) * step
        zeros, ends = np.zeros_like(ticks), np.full_like(ticks, half)
        # Grid lines from a to b: north-south ones at each east tick, then east-west ones.
        self.grid_a = np.concatenate([np.column_stack([ticks, -ends, zeros]),
                                      np.column_stack([-ends, ticks, zeros])])
        self.grid_b = np.concatenate([np.column_stack([ticks, ends, zeros]),
                                      np.column_stack([ends, ticks, zeros])])

    @classmethod
    def for_shot(cls, shot, width: int, extent: float = 0.0, **kwargs) -> SceneRenderer:
        """Renderer of `shot`'s scene with its camera; without a `ground` object the grid covers
        `extent` (say, the path's) with a margin, so motion stays visible over empty scenes. With a
        terrain model, its surface is the ground."""
        intr = Intrinsics.for_camera(shot.camera.hfov, shot.camera.aspect, width)
        ground = max(200.0, 2 * extent + 100.0)
        if shot.terrain is not None:
            kwargs = {"terrain": shot.terrain, "ground_alt": shot.ground_alt, **kwargs}
        return cls(shot.scene, intr, ground, **kwargs)

    @classmethod
    def for_plan(cls, result, width: int, **kwargs) -> SceneRenderer:
        """Renderer of a plan's scene, its grid covering the path."""
        extent = float(np.abs(result.trajectory.position[:, :2]).max())
        return cls.for_shot(result.shot, width, extent=extent, **kwargs)

    # ---- rendering
    def render(self, view: View, markers: tuple[Marker, ...] = ()) -> np.ndarray:
        """(H, W, 3) uint8 image of the scene from `view`. `markers` (say, a look_at target) are
        annotations: drawn over the scene, so a target inside a box still shows where it is."""
        from PIL import Image, ImageDraw

        intr = self.draw_intr
        img = Image.fromarray(self._background(view, intr))
        draw = ImageDraw.Draw(img)
        items = self._solid_items(view) + self._point_items(view, self.points)
        if not self.meshes:
            self._draw_ground(draw, view, intr)
        for mesh in self.meshes:
            items += self._terrain_items(mesh, view)
        items.sort(key=lambda it: -it[0])
        for _, kind, payload in items:
            if kind == "poly":
                pts, colour, edge = payload
                draw.polygon(pts.ravel().tolist(), fill=colour, outline=edge)
            else:
                self._draw_point(draw, *payload)
        for _, _, payload in self._point_items(view, markers):
            self._draw_point(draw, *payload)
        if self.supersample > 1:
            img = img.reduce(self.supersample)
        return np.asarray(img)

    def _background(self, view: View, intr: Intrinsics) -> np.ndarray:
        rows = np.arange(intr.height) + 0.5
        horizon = horizon_row(view, intr)
        # The sky pales toward the horizon over 60% of the image height above it.
        t = np.clip((horizon - rows) / (0.6 * intr.height), 0.0, 1.0)[:, None]
        sky = (SKY_HORIZON * (1 - t) + SKY_TOP * t).astype(np.uint8)
        col = np.where((rows < horizon)[:, None], sky, FAR_GROUND)
        return np.broadcast_to(col[:, None, :], (intr.height, intr.width, 3)).copy()

    def _draw_ground(self, draw, view: View, intr: Intrinsics) -> None:
        poly = clip_near(to_camera(self.ground, view))
        if len(poly) >= 3:
            draw.polygon([tuple(p) for p in _pixels(poly, intr)], fill=GROUND)
        a, b = clip_segments_near(to_camera(self.grid_a, view), to_camera(self.grid_b, view))
        pa, pb = _pixels(a, intr), _pixels(b, intr)
        width = self.supersample
        for p, q in zip(pa, pb, strict=True):
            draw.line([tuple(p), tuple(q)], fill=GRID, width=width)

    def _solid_items(self, view: View) -> list:
        items = []
        cam_pos = view.position
        axes = camera_axes(view.heading_rad, view.pitch_rad)
        for solid in self.solids:
            depth = float(np.linalg.norm(np.clip(cam_pos, solid.lo, solid.hi) - cam_pos))
            centres = np.array([f.mean(axis=0) for f in solid.faces])
            facing = np.einsum("fj,fj->f", solid.normals, centres - cam_pos) < 0
            shade = 0.5 + 0.5 * np.clip(solid.normals @ SUN, 0.0, 1.0)
            for f in np.flatnonzero(facing):
                poly = clip_near((solid.faces[f] - cam_pos) @ axes.T)
                if len(poly) < 3:
                    continue
                colour = tuple(int(c) for c in np.clip(solid.colour * shade[f], 0, 255))
                edge = tuple(int(c * 0.6) for c in colour)
                items.append((depth, "poly", (_pixels(poly, self.draw_intr), colour, edge)))
        return items

    def _terrain_items(self, mesh, view: View) -> list:
        """A terrain mesh's quads in view, with their distances, for the painter's sort."""
        intr = self.draw_intr
        cam = to_camera(mesh.vertices, view)
        px = _pixels(cam, intr)
        seen, partly, depth, colours = mesh.in_view(view.position, cam, px, intr.width, intr.height, NEAR)
        edges = (colours * 0.9).astype(int)
        # An edge is drawn whole by Pillow, even where it runs far off the image: a quad much larger than the
        # image (under the camera) is filled without its outline.
        corners = px[mesh.quads[seen]]
        small = (np.ptp(corners, axis=1) < 4 * max(intr.width, intr.height)).all(axis=1)
        items = [(depth[q], "poly", (px[mesh.quads[q]], tuple(colours[q].tolist()),
                                     tuple(edges[q].tolist()) if ok else None))
                 for q, ok in zip(seen, small, strict=True)]
        for q in partly:
            poly = clip_near(cam[mesh.quads[q]])
            if len(poly) >= 3:
                items.append((depth[q], "poly", (_pixels(poly, intr), tuple(colours[q].tolist()), None)))
        return items

    def _point_items(self, view: View, markers) -> list:
        if not markers:
            return []
        pos = np.array([m.position for m in markers])
        cam = to_camera(pos, view)
        px = _pixels(cam, self.draw_intr)
        return [(float(np.linalg.norm(c)), "point", (p, m)) for c, p, m in zip(cam, px, markers, strict=True)
                if c[2] >= NEAR]

    def _draw_point(self, draw, pixel: np.ndarray, marker: Marker) -> None:
        r = max(3.0, self.draw_intr.height / 90)
        x, y = float(pixel[0]), float(pixel[1])
        draw.ellipse([x - r, y - r, x + r, y + r], fill=marker.colour, outline=(40, 20, 20))
        if marker.name:
            draw.text((x + 1.5 * r, y - 1.5 * r), marker.name, fill=(20, 20, 20),
                      font=font(max(8, round(3 * r))))


@functools.lru_cache(maxsize=8)
def font(size: int):
    """Pillow's bundled font at `size` pixels (the same on every machine)."""
    from PIL import ImageFont

    return ImageFont.load_default(size=size)
