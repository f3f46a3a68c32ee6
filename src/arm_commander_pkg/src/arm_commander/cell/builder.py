"""Build a :class:`~arm_commander.cell.description.CellDescription` in code.

    cell = (CellBuilder(root="world")
            .frame("fixture", pose=[0.8, 0.0, 0.4, 0, 0, 0])
            .box("table", (0.6, 0.6, 0.02), frame="fixture", pose=[0, 0, -0.01, 0, 0, 0])
            .textured_quad("label", (0.1, 0.1), "label.png", frame="fixture", pose=[0, 0, 0.001, 0, 0, 0])
            .build())

Frames must be added before the frames and objects that hang on them. Every method returns the
builder; :meth:`CellBuilder.build` validates the whole tree.
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence

from arm_commander.cell.description import (
    DEFAULT_RGBA,
    Box,
    CellDescription,
    CellObject,
    Cylinder,
    Frame,
    Mesh,
    Shape,
    Sphere,
    TexturedMesh,
    TexturedQuad,
)

__all__ = ["CellBuilder"]


class CellBuilder:
    """Collects frames, objects, plug-in specs and extras; :meth:`build` makes the description."""

    def __init__(self, root: str = "world") -> None:
        self.root = root
        self._frames: List[Frame] = []
        self._objects: List[CellObject] = []
        self._plugins: List[str] = []
        self._extras: Dict[str, Any] = {}

    def frame(self, name: str, pose: Any = None, parent: Optional[str] = None,
              true_offset: Any = None) -> "CellBuilder":
        """A frame at ``pose`` (default identity) in ``parent`` (default the root)."""
        self._frames.append(Frame(name, parent or self.root, pose if pose is not None else [0.0] * 6, true_offset))
        return self

    def add(self, name: str, shape: Shape, *, frame: Optional[str] = None, pose: Any = None,
            collision: Optional[bool] = None, visual: bool = True,
            rgba: Sequence[float] = DEFAULT_RGBA) -> "CellBuilder":
        """An object of any shape; ``collision`` defaults to True except for textured quads."""
        if collision is None:
            collision = not isinstance(shape, TexturedQuad)
        self._objects.append(CellObject(name, shape, frame or self.root, pose if pose is not None else [0.0] * 6,
                                        collision=collision, visual=visual, rgba=tuple(rgba)))  # type: ignore[arg-type]
        return self

    def box(self, name: str, size: Sequence[float], **options: Any) -> "CellBuilder":
        """A box of full edge lengths ``size`` (see :meth:`add` for the options)."""
        return self.add(name, Box(tuple(size)), **options)  # type: ignore[arg-type]

    def sphere(self, name: str, radius: float, **options: Any) -> "CellBuilder":
        """A sphere."""
        return self.add(name, Sphere(radius), **options)

    def cylinder(self, name: str, radius: float, length: float, **options: Any) -> "CellBuilder":
        """A cylinder along z."""
        return self.add(name, Cylinder(radius, length), **options)

    def mesh(self, name: str, path: str, scale: Sequence[float] = (1.0, 1.0, 1.0), **options: Any) -> "CellBuilder":
        """A mesh file."""
        return self.add(name, Mesh(path, tuple(scale)), **options)  # type: ignore[arg-type]

    def textured_quad(self, name: str, size: Sequence[float], texture: str, **options: Any) -> "CellBuilder":
        """An image on a flat rectangle (visual only)."""
        return self.add(name, TexturedQuad(tuple(size), texture), **options)  # type: ignore[arg-type]

    def textured_mesh(self, name: str, path: str, texture: str, **options: Any) -> "CellBuilder":
        """A mesh with UVs and its image."""
        return self.add(name, TexturedMesh(path, texture), **options)

    def sim_plugin(self, spec: str) -> "CellBuilder":
        """A simulator plug-in the cell needs (``module:attr``, see arm_commander.sim.plugins)."""
        self._plugins.append(spec)
        return self

    def extra(self, key: str, value: Any) -> "CellBuilder":
        """Application data carried along untouched (plug-ins read it)."""
        self._extras[key] = value
        return self

    def build(self, source: str = "<python>") -> CellDescription:
        """The validated description."""
        return CellDescription(self.root, tuple(self._frames), tuple(self._objects), tuple(self._plugins),
                               dict(self._extras), source)
