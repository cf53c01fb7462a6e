"""Flat rectangular meshes of the chute, written as ASCII STL.

Each rectangle is split into square-ish tiles no larger than a given size, two
triangles a tile: LIGGGHTS crashes at set-up on large triangles in a domain with
a periodic width (field notes), and small tiles keep its mesh neighbour lists
short.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coupling.dem.decktext import number


@dataclass(frozen=True)
class Rectangle:
    """A planar rectangle ``origin + s * edge_u + t * edge_v``, ``s, t`` in [0, 1].

    The facet normal is ``edge_u x edge_v`` (right-handed), pointing to the side
    the particles are on.
    """

    origin: tuple[float, float, float]
    edge_u: tuple[float, float, float]
    edge_v: tuple[float, float, float]

    def normal(self) -> np.ndarray:
        """Unit normal."""
        n = np.cross(self.edge_u, self.edge_v)
        return n / np.linalg.norm(n)

    def triangles(self, max_tile: float) -> list[np.ndarray]:
        """The rectangle as triangles (3 x 3 vertex arrays) on tiles no longer than ``max_tile``."""
        o, u, v = (np.asarray(a, dtype=float) for a in (self.origin, self.edge_u, self.edge_v))
        nu = max(1, math.ceil(np.linalg.norm(u) / max_tile - 1e-9))
        nv = max(1, math.ceil(np.linalg.norm(v) / max_tile - 1e-9))
        out = []
        for i in range(nu):
            for j in range(nv):
                p00 = o + u * (i / nu) + v * (j / nv)
                p10 = o + u * ((i + 1) / nu) + v * (j / nv)
                p11 = o + u * ((i + 1) / nu) + v * ((j + 1) / nv)
                p01 = o + u * (i / nu) + v * ((j + 1) / nv)
                out += [np.array([p00, p10, p11]), np.array([p00, p11, p01])]
        return out


def stl_text(name: str, rectangles: list[Rectangle], max_tile: float) -> str:
    """ASCII STL of a solid made of rectangles.

    Parameters
    ----------
    name : str
        Solid name (an identifier chosen by the code, never user text).
    rectangles : list of Rectangle
        The faces.
    max_tile : float
        Largest tile edge, m.

    Returns
    -------
    str
        The STL file's text; numbers are formatted deterministically.
    """
    lines = [f"solid {name}"]
    for rect in rectangles:
        nx, ny, nz = (number(c) for c in rect.normal())
        for tri in rect.triangles(max_tile):
            lines.append(f"  facet normal {nx} {ny} {nz}")
            lines.append("    outer loop")
            lines += [f"      vertex {number(p[0])} {number(p[1])} {number(p[2])}" for p in tri]
            lines.append("    endloop")
            lines.append("  endfacet")
    lines.append(f"endsolid {name}")
    return "\n".join(lines) + "\n"


def read_stl_triangles(text: str) -> np.ndarray:
    """Vertices of an ASCII STL text, shape (n_triangles, 3, 3)."""
    verts = [[float(v) for v in line.split()[1:4]] for line in text.splitlines() if line.strip().startswith("vertex")]
    return np.array(verts, dtype=float).reshape(-1, 3, 3)
