"""Common part of the commander node's service capabilities over one shared MoveGroup."""
from __future__ import annotations

from typing import Callable, List

import numpy as np


class GroupServices:
    """Services over one MoveGroup. ``current_q()`` gives the configuration to use for
    link-relative frames and attaching; ``lock`` serialises changes with the broadcasters, and
    ``changed()`` tells them (TF, markers, registry) to republish after a change."""

    def __init__(self, names: dict, group, current_q: Callable[[], np.ndarray], lock, changed: Callable[[], None]):
        self.group = group
        self.current_q = current_q
        self.lock = lock
        self.changed = changed
        self.services: List = self._advertise(names)

    def _advertise(self, names: dict) -> List:
        """Create and return this capability's rospy.Service objects."""
        raise NotImplementedError

    def current_q_or_none(self):
        """The latest configuration, or None before the first joint state (for checks that
        have a neutral fallback, e.g. the workspace bound of a link-relative custom frame)."""
        try:
            return self.current_q()
        except ValueError:
            return None

    def _change(self, fn, *args, **kwargs) -> None:
        """Run one scene change under the lock, then let the broadcasters republish."""
        with self.lock:
            fn(*args, **kwargs)
        self.changed()
