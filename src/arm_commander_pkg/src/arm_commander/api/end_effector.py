"""The end-effector state a core reports (:meth:`GeneralCommander.get_end_effector_state`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

__all__ = ["EndEffectorState"]


@dataclass(frozen=True)
class EndEffectorState:
    """A named end-effector command as the driver's I/O shows it now.

    ``state``: the configured state whose outputs the driver's I/O shows (None when the outputs
    match none of them, e.g. before anything was switched, or before the first I/O reading);
    ``sensors``: name -> the digital input (True when on); ``stamp``: robot time of the I/O
    reading [s]; ``attached``: the scene objects attached through this command now.
    """

    command: str
    state: Optional[str]
    sensors: Dict[str, bool] = field(default_factory=dict)
    stamp: float = 0.0
    attached: Tuple[str, ...] = ()
