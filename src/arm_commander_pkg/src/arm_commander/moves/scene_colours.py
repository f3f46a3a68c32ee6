"""Display colours of scene objects and workspace walls (the published ``rgba=`` keywords).

Colours are display data only: the planning scene and collision checks never read them. The
in-process core keeps one :class:`SceneColours` for ``get_object``; the commander node keeps
one for its services and its RViz markers. Objects without a colour are drawn in the default.
"""
from __future__ import annotations

import threading
from typing import Any, Dict, Iterable, Optional, Tuple, Type

from arm_commander.validation.checks import rgba_colour

__all__ = ["SceneColours", "WALLS_DEFAULT_RGBA", "RGBA"]

RGBA = Tuple[float, float, float, float]
#: The published default colour of the workspace walls (translucent purple).
WALLS_DEFAULT_RGBA: RGBA = (0.6, 0.0, 0.6, 0.05)


class SceneColours:
    """Object name -> rgba, and the walls' rgba; thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._objects: Dict[str, RGBA] = {}
        self._walls: RGBA = WALLS_DEFAULT_RGBA

    @staticmethod
    def check(rgba: Any, name: str = "rgba", *, error: Type[Exception] = ValueError) -> Optional[RGBA]:
        """None, or 4 finite numbers in [0, 1] as a tuple (``error`` naming the value)."""
        return rgba_colour(rgba, name, error=error)

    def set_object(self, name: str, rgba: Optional[RGBA]) -> None:
        """The colour of object ``name`` from now on (None: the default). A new object of a
        removed one's name starts from its own colour, never the old one's."""
        with self._lock:
            if rgba is None:
                self._objects.pop(name, None)
            else:
                self._objects[name] = rgba

    def object(self, name: str) -> Optional[RGBA]:
        with self._lock:
            return self._objects.get(name)

    def keep_only(self, names: Iterable[str]) -> None:
        """Forget the colours of objects that no longer exist."""
        alive = set(names)
        with self._lock:
            for name in [n for n in self._objects if n not in alive]:
                del self._objects[name]

    def set_walls(self, rgba: Optional[RGBA]) -> None:
        with self._lock:
            self._walls = WALLS_DEFAULT_RGBA if rgba is None else rgba

    def walls(self) -> RGBA:
        with self._lock:
            return self._walls
