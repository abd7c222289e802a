"""SP_op's work that depends on the object alone, done once per planning model (thesis 2.1.5):
its stable resting faces (the convex hull's facets whose polygon holds the projected mass centre,
placements.stable_placements). The world model keeps one planning model per ObjMod (id,
revision) or per inline mesh digest, so a repeated request on the same object reuses them; what
depends on the support and the other objects (where it rests, collisions) is computed per request."""
from __future__ import annotations

from .placements import Placement, stable_placements

KEEP = 32   # objects whose placements are kept


class PlacementCache:
    """`hits` and `misses` count the requests that found, or computed, an object's placements."""

    def __init__(self, keep: int = KEEP):
        self.keep, self.hits, self.misses = keep, 0, 0
        self._cache: dict[int, tuple] = {}   # id(model) -> (model, placements): the model kept alive

    def stable(self, model) -> list[Placement]:
        """The stable placements of a planning model (gp_node.planner.ObjectModel)."""
        found = self._cache.get(id(model))
        if found is not None and found[0] is model:
            self.hits += 1
            return found[1]
        self.misses += 1
        if len(self._cache) >= self.keep:
            self._cache.pop(next(iter(self._cache)))
        placed = stable_placements(model.mesh, model.inertia.center)
        self._cache[id(model)] = (model, placed)
        return placed
