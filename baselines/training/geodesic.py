"""Water-path (geodesic) distance to an end point on a field with land (training only).

The vehicle of ``AUVInformative-v0`` may cross a node only if it is water or lies within
``harbour_radius`` of the episode's start or end (the env's land and harbour rules,
docs/MODEL.md section 6: land is read at the nearest grid node). :func:`water_distance`
gives every grid node's shortest-path length to the end over those nodes, on the 8-neighbour
grid graph (edge length the Euclidean length of the step; a diagonal step needs both of
its nodes passable), by Dijkstra (``scipy.sparse.csgraph``). On open water the 8-neighbour
metric overestimates the straight distance by at most ``sqrt(4 - 2 sqrt 2) - 1`` (8.2 %);
behind a coast it follows the water around it, where the straight distance points into
land. Nodes with no water path to the end get ``inf``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from auv_gym.fields import UncertaintyField

FloatArray = NDArray[np.float64]

#: The 4 forward neighbour offsets ``(dj, di)`` of the 8-neighbour graph (undirected).
_OFFSETS = ((0, 1), (1, 0), (1, 1), (1, -1))


def passable(
    field: UncertaintyField, harbours: Sequence[FloatArray], radius: float
) -> NDArray[np.bool_]:
    """``(H, W)``: water nodes and the nodes within ``radius`` of any of ``harbours``."""
    x, y = np.meshgrid(field.lon, field.lat)
    ok = ~np.asarray(field.land, dtype=bool)
    for h in harbours:
        ok |= np.hypot(x - float(h[0]), y - float(h[1])) <= radius
    return ok


def nearest_node(field: UncertaintyField, p: FloatArray) -> tuple[int, int]:
    """``(j, i)`` of the grid node nearest ``p`` (clipped into the grid)."""
    lon, lat = field.lon, field.lat
    i = int(np.clip(np.rint((float(p[0]) - lon[0]) / (lon[1] - lon[0])), 0, lon.size - 1))
    j = int(np.clip(np.rint((float(p[1]) - lat[0]) / (lat[1] - lat[0])), 0, lat.size - 1))
    return j, i


def water_distance(
    field: UncertaintyField, end: FloatArray, harbours: Sequence[FloatArray], radius: float
) -> FloatArray:
    """``(H, W)`` shortest water-path length from each node to ``end``'s nearest node.

    Passable nodes: :func:`passable` (``harbours`` should hold the start and the end).
    Raises ``ValueError`` if ``end``'s nearest node is not passable.
    """
    ok = passable(field, harbours, radius)
    h, w = ok.shape
    dx = float(field.lon[1] - field.lon[0])
    dy = float(field.lat[1] - field.lat[0])
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, lengths = [], [], []
    for dj, di in _OFFSETS:
        a = (slice(0, h - dj), slice(max(0, -di), w - max(0, di)))
        b = (slice(dj, h), slice(max(0, di), w - max(0, -di)))
        both = ok[a] & ok[b]
        rows.append(idx[a][both])
        cols.append(idx[b][both])
        lengths.append(np.full(int(both.sum()), np.hypot(dj * dy, di * dx)))
    n = h * w
    graph = coo_matrix(
        (np.concatenate(lengths), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    j, i = nearest_node(field, end)
    if not ok[j, i]:
        raise ValueError(f"end {tuple(map(float, end))} is on land outside every harbour")
    return np.asarray(
        dijkstra(graph, directed=False, indices=int(idx[j, i])), dtype=np.float64
    ).reshape(h, w)
