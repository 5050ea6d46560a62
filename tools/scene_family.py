#!/usr/bin/env python3
"""A family of scenes nobody tuned for: randomised rooms, walls, doors, windows and furniture
under every light type, for measuring indirect visibility (tools/visibility.py, tests).

    .venv/bin/python tools/scene_family.py 7 --out /tmp/family7.json   # instance of seed 7

`instance(seed)` is deterministic in its seed (numpy's PCG64): one to three rooms in a row of 1 to
12 m each (log-uniform), one ceiling height, walls 2 to 30 cm thick (boxes, so every wall has two
faces), a door in every partition wall, windows in the outer walls and a skylight at random,
pillars, thin panels (1 to 3 cm boxes standing on the floor), furniture-sized boxes, some glossy
floors; one or two lights: spots and point lights placed in the open, near a wall or just under
the ceiling (5 mm to 30 cm from it, spots then aimed along it: grazing), or a directional light
through a window or the skylight. The camera stands in one of the rooms, in half of the
instances one the light is not in: there, the only indirect light comes through a door, so
light that a method puts on the far side of a wall is a leak.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

GREYS = ((0.75, 0.75, 0.75), (0.6, 0.6, 0.6), (0.8, 0.78, 0.72))


@dataclass
class Room:
    x0: float  # interior x range; every room spans z ∈ [0, depth], y ∈ [0, height]
    x1: float
    depth: float
    height: float

    def inside(self, rng, margin: float) -> np.ndarray:
        m = min(margin, 0.45 * (self.x1 - self.x0), 0.45 * self.depth, 0.45 * self.height)
        return np.array([rng.uniform(self.x0 + m, self.x1 - m), rng.uniform(m, self.height - m),
                         rng.uniform(m, self.depth - m)])


@dataclass
class Instance:
    seed: int
    scene: dict
    rooms: list[Room]
    light_rooms: list[int]
    camera_room: int
    features: dict = field(default_factory=dict)  # what the instance is made of (for reports)

    def write(self, path: Path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.scene, indent=1))
        return path


def _box(lo, hi, albedo, roughness=None, name=None) -> dict:
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    m = {"box": {"min": [round(float(v), 5) for v in lo], "max": [round(float(v), 5) for v in hi]},
         "albedo": [round(float(a), 3) for a in albedo], "roughness": roughness}
    if name:
        m["name"] = name
    return m


def _slab(axis: int, lo: np.ndarray, hi: np.ndarray, hole, albedo, name) -> list[dict]:
    """A wall box [lo, hi] with an optional rectangular hole through it along `axis`:
    hole = ((u0, u1), (v0, v1)) in the two other axes (in order), cut as up to four boxes."""
    if hole is None:
        return [_box(lo, hi, albedo, name=name)]
    (u, v) = [a for a in range(3) if a != axis]
    (u0, u1), (v0, v1) = hole
    parts = []
    for (ulo, uhi, vlo, vhi) in ((lo[u], u0, lo[v], hi[v]), (u1, hi[u], lo[v], hi[v]),
                                 (u0, u1, lo[v], v0), (u0, u1, v1, hi[v])):
        if uhi - ulo > 1e-4 and vhi - vlo > 1e-4:
            a, b = lo.copy(), hi.copy()
            a[u], b[u], a[v], b[v] = ulo, uhi, vlo, vhi
            parts.append(_box(a, b, albedo, name=f"{name}_{len(parts)}"))
    return parts


def _loguniform(rng, lo, hi) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def instance(seed: int) -> Instance:
    rng = np.random.default_rng(seed)
    n_rooms = int(rng.choice([1, 2, 2, 3]))
    widths = [_loguniform(rng, 1.0, 12.0) for _ in range(n_rooms)]
    depth = _loguniform(rng, 1.0, 12.0)
    size = max(widths + [depth])
    height = float(np.clip(rng.uniform(0.5, 0.9) * math.sqrt(np.mean(widths) * depth), 0.8, 4.5))
    t = _loguniform(rng, 0.02, 0.30)
    # furniture and openings scale with the room (a 1 m room holds a Cornell box's blocks)
    rooms, x = [], 0.0
    for w in widths:
        rooms.append(Room(x, x + w, depth, height))
        x += w + t
    X0, X1 = rooms[0].x0, rooms[-1].x1
    grey = GREYS[int(rng.integers(len(GREYS)))]
    floor_rough = float(rng.uniform(0.05, 0.4)) if rng.random() < 0.25 else None
    meshes = [_box([X0 - t, -t, -t], [X1 + t, 0, depth + t], grey, floor_rough, "floor")]

    kinds = []
    for _ in range(1 if rng.random() < 0.7 else 2):
        kinds.append(str(rng.choice(["spot", "spot", "point", "directional"])))
    skylight = "directional" in kinds and rng.random() < 0.5 or rng.random() < 0.15
    sky_room = int(rng.integers(n_rooms))
    sky_hole = None
    if skylight:
        r = rooms[sky_room]
        cx, cz = r.inside(rng, 0.3 * min(r.x1 - r.x0, depth))[[0, 2]]
        hw, hd = 0.15 * (r.x1 - r.x0), 0.15 * depth
        sky_hole = ((cx - hw, cx + hw), (cz - hd, cz + hd))
    meshes += _slab(1, np.array([X0 - t, height, -t]), np.array([X1 + t, height + t, depth + t]),
                    sky_hole, grey, "ceiling")
    # outer walls: back (z < 0), front (z > depth), left, right; windows at random
    windows = []
    for wall, (lo, hi, axis) in {
        "back": ([X0 - t, 0, -t], [X1 + t, height, 0], 2),
        "front": ([X0 - t, 0, depth], [X1 + t, height, depth + t], 2),
        "left": ([X0 - t, 0, 0], [X0, height, depth], 0),
        "right": ([X1, 0, 0], [X1 + t, height, depth], 0),
    }.items():
        hole = None
        if rng.random() < (0.5 if "directional" in kinds and not skylight else 0.2):
            if axis == 2:
                r = rooms[int(rng.integers(n_rooms))]
                span, c = r.x1 - r.x0, rng.uniform(r.x0 + 0.3 * (r.x1 - r.x0), r.x1 - 0.3 * (r.x1 - r.x0))
            else:
                span, c = depth, rng.uniform(0.3 * depth, 0.7 * depth)
            hw = 0.5 * rng.uniform(0.15, 0.4) * span
            hole = ((c - hw, c + hw), (0.35 * height, 0.8 * height))
            windows.append((wall, hole))
        albedo = grey if rng.random() < 0.6 else rng.uniform(0.2, 0.85, 3)
        # a hole through a z wall is in (x, y); through an x wall in (y, z): _slab's axis order
        if hole is not None and axis == 0:
            hole = (hole[1], hole[0])
        meshes += _slab(axis, np.array(lo, float), np.array(hi, float), hole, albedo, wall)
    # partition walls, each with a door
    doors = []
    for i in range(n_rooms - 1):
        a, b = rooms[i].x1, rooms[i + 1].x0
        dw = min(rng.uniform(0.7, 1.2) * min(1.0, depth / 3), 0.6 * depth)
        dh = min(rng.uniform(1.9, 2.2), 0.8 * height) if height > 2.4 else 0.75 * height
        zc = rng.uniform(dw / 2 + 0.1 * depth, depth - dw / 2 - 0.1 * depth)
        doors.append((i, zc, dw, dh))
        meshes += _slab(0, np.array([a, 0, 0]), np.array([b, height, depth]),
                        ((0.0, dh), (zc - dw / 2, zc + dw / 2)), grey, f"partition{i}")
    # furniture: pillars, thin panels, boxes; sizes scale with the room's smaller side
    counts = {"pillars": 0, "panels": 0, "boxes": 0}
    for r in rooms:
        s = float(np.clip(min(r.x1 - r.x0, depth) / 4, 0.2, 1.5))
        for _ in range(int(rng.integers(0, 3))):
            c, half = r.inside(rng, 0.6 * s), rng.uniform(0.1, 0.3) * s
            meshes.append(_box([c[0] - half, 0, c[2] - half], [c[0] + half, height, c[2] + half],
                               rng.uniform(0.2, 0.85, 3), name=f"pillar{len(meshes)}"))
            counts["pillars"] += 1
        for _ in range(int(rng.integers(0, 3))):
            c = r.inside(rng, 0.6 * s)
            thick, half, top = rng.uniform(0.01, 0.03), rng.uniform(0.25, 1.0) * s, rng.uniform(0.3, 0.9) * height
            if rng.random() < 0.5:
                lo, hi = [c[0] - half, 0, c[2] - thick / 2], [c[0] + half, top, c[2] + thick / 2]
            else:
                lo, hi = [c[0] - thick / 2, 0, c[2] - half], [c[0] + thick / 2, top, c[2] + half]
            meshes.append(_box(lo, hi, rng.uniform(0.2, 0.85, 3), name=f"panel{len(meshes)}"))
            counts["panels"] += 1
        for _ in range(int(rng.integers(1, 5))):
            c = r.inside(rng, 0.6 * s)
            half = rng.uniform(0.1, 0.6, 3) * s
            half[1] = min(half[1], 0.4 * height)
            rough = float(rng.uniform(0.1, 0.5)) if rng.random() < 0.15 else None
            meshes.append(_box([c[0] - half[0], 0, c[2] - half[2]], [c[0] + half[0], 2 * half[1], c[2] + half[2]],
                               rng.uniform(0.2, 0.85, 3), rough, f"box{len(meshes)}"))
            counts["boxes"] += 1

    lights, light_rooms, placements = [], [], []
    for kind in kinds:
        li = int(rng.integers(n_rooms))
        r = rooms[li]
        scale = min(r.x1 - r.x0, depth, height)
        power = 4.0 * float(np.mean([r.x1 - r.x0, depth])) ** 2  # a room of any size gets light
        colour = rng.uniform(0.8, 1.0, 3)
        if kind == "directional":
            if sky_hole is not None:
                d = np.array([rng.uniform(-0.4, 0.4), -1.0, rng.uniform(-0.4, 0.4)])
                li = sky_room
            elif windows:
                wall, _ = windows[int(rng.integers(len(windows)))]
                inward = {"back": [0, 0, 1], "front": [0, 0, -1], "left": [1, 0, 0], "right": [-1, 0, 0]}[wall]
                d = np.array(inward, float) * rng.uniform(0.6, 1.0) + np.array([0, -rng.uniform(0.3, 1.0), 0])
                d += np.array([rng.uniform(-0.3, 0.3), 0, rng.uniform(-0.3, 0.3)]) * (1 - np.abs(inward))
            else:
                kind = "point"
        if kind == "directional":
            lights.append({"type": "directional", "direction": (d / np.linalg.norm(d)).round(5).tolist(),
                           "irradiance": (6.0 * colour).round(4).tolist()})
            placements.append("through an opening")
            light_rooms.append(li)
            continue
        where = str(rng.choice(["open", "wall", "ceiling"]))
        gap = _loguniform(rng, 0.005, 0.3) * min(1.0, scale)
        if where == "open":
            p = r.inside(rng, 0.2 * scale)
        elif where == "ceiling":
            p = r.inside(rng, 0.2 * scale)
            p[1] = height - gap
        else:
            p = r.inside(rng, 0.2 * scale)
            side = int(rng.integers(2))
            p[2] = gap if side == 0 else depth - gap
        placements.append(f"{where}" + ("" if where == "open" else f" {gap * 100:.1f} cm"))
        light_rooms.append(li)
        if kind == "point":
            lights.append({"type": "point", "position": p.round(5).tolist(),
                           "intensity": (power / (4 * math.pi) * colour).round(5).tolist()})
            continue
        if where == "ceiling" and rng.random() < 0.5:  # grazing: aimed along the ceiling
            aim = p + np.array([rng.uniform(-1, 1), -0.05, rng.uniform(-1, 1)])
        elif where == "wall" and rng.random() < 0.5:  # grazing along the wall
            aim = p + np.array([rng.uniform(-1, 1), rng.uniform(-0.6, 0.2), 0.0])
        else:
            aim = r.inside(rng, 0.05 * scale)
            aim[1] = 0.0 if rng.random() < 0.6 else aim[1]
        if np.linalg.norm(aim - p) < 1e-3:
            aim = p + np.array([0.0, -1.0, 0.0])
        cutoff = float(rng.uniform(25, 70))
        lights.append({"type": "spot", "position": p.round(5).tolist(), "target": np.asarray(aim).round(5).tolist(),
                       "intensity": (power / math.pi * colour).round(5).tolist(),
                       "cutoff_deg": round(cutoff, 2), "beam_width_deg": round(cutoff * rng.uniform(0.5, 0.9), 2)})

    # the camera: half the time in a room without a light (it then sees what comes through a door)
    dark = [i for i in range(n_rooms) if i not in light_rooms]
    ci = int(rng.choice(dark)) if dark and rng.random() < 0.5 else int(rng.choice(light_rooms))
    r = rooms[ci]
    eye = r.inside(rng, 0.15 * min(r.x1 - r.x0, depth))
    eye[1] = rng.uniform(0.35, 0.8) * height
    target = r.inside(rng, 0.05)
    target[1] = rng.uniform(0.1, 0.5) * height
    if np.linalg.norm((target - eye)[[0, 2]]) < 0.3 * min(r.x1 - r.x0, depth):
        # look across the room: from the eye towards the far half
        centre = np.array([(r.x0 + r.x1) / 2, 0.3 * height, depth / 2])
        target = centre + (centre - eye) * np.array([1, 0, 1])
    scene = {
        "_comment": f"scene family instance {seed} (tools/scene_family.py): {n_rooms} room(s), "
                    f"walls {t * 100:.1f} cm, lights {', '.join(f'{k} ({w})' for k, w in zip(kinds, placements))}",
        "camera": {"eye": eye.round(5).tolist(), "target": target.round(5).tolist(), "up": [0, 1, 0],
                   "fov_y_deg": round(float(rng.uniform(50, 70)), 2)},
        "lights": lights,
        "meshes": meshes,
        "render": {"width": 160, "height": 120},
    }
    features = {"rooms": n_rooms, "size_m": round(size, 2), "wall_cm": round(t * 100, 1),
                "lights": [f"{k} {w}" for k, w in zip(kinds, placements)],
                "camera_in_lit_room": ci in light_rooms, "glossy_floor": floor_rough is not None,
                "doors": len(doors), "windows": len(windows), "skylight": sky_hole is not None, **counts}
    return Instance(seed, scene, rooms, light_rooms, ci, features)


def two_rooms() -> dict:
    """The fixed room-scale leak case: two rooms of 3 × 4 × 2.5 m split by a 10 cm wall with a
    1 × 2 m door, the spot in room A aimed away from the wall, the camera in room B (where the
    one-bounce light is exactly 0 except around the door)."""
    grey, t, h = GREYS[0], 0.1, 2.5
    meshes = [_box([-3.1, -t, -t], [3.2, 0, 4.1], grey, name="floor"),
              _box([-3.1, h, -t], [3.2, h + t, 4.1], grey, name="ceiling"),
              _box([-3.1, 0, -t], [3.2, h, 0], grey, name="back"),
              _box([-3.1, 0, 4], [3.2, h, 4.1], grey, name="front"),
              _box([-3.1, 0, 0], [-3, h, 4], [0.7, 0.3, 0.2], name="left"),
              _box([3.1, 0, 0], [3.2, h, 4], [0.2, 0.35, 0.7], name="right")]
    meshes += _slab(0, np.array([0, 0, 0.0]), np.array([t, h, 4.0]), ((0, 2.0), (0.5, 1.5)), grey, "wall")
    return {"_comment": two_rooms.__doc__.split("\n\n")[0].replace("\n    ", " "),
            "camera": {"eye": [2.9, 1.6, 3.8], "target": [0.5, 0.6, 0.8], "up": [0, 1, 0], "fov_y_deg": 65},
            "lights": [{"type": "spot", "position": [-0.5, 2.2, 2.5], "target": [-2.5, 0.0, 2.5],
                        "intensity": [20, 20, 20], "cutoff_deg": 45, "beam_width_deg": 30}],
            "meshes": meshes, "render": {"width": 160, "height": 120}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("seed", type=int)
    ap.add_argument("--out", type=Path, required=True, help="the scene JSON to write")
    a = ap.parse_args(argv)
    inst = instance(a.seed)
    inst.write(a.out)
    print(f"{a.out}: {json.dumps(inst.features)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
