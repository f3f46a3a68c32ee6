"""The ROS core's end-effector calls: the commander node's ``end_effector/{list,set,get_state}``
services (a mixin of :class:`~.client_core.RosCore`, which provides ``_call`` and
``_changing_call``). Bad names come back as the in-process core's ValueErrors; a driver
refusal as (False, the node's reason)."""
from __future__ import annotations

from typing import Dict, List, Optional, Sequence, Tuple

from arm_commander_pkg.srv import GetEndEffectorState, ListEndEffectorCommands, SetEndEffector

from arm_commander.api.end_effector import EndEffectorState
from arm_commander.planning.errors import InvalidInputError
from arm_commander.validation.checks import short_repr

__all__ = ["EndEffectorClient"]


def _text(value, what: str) -> str:
    if not isinstance(value, str):
        raise InvalidInputError(f"{what}: expected a name, got {short_repr(value)}")
    return value


class EndEffectorClient:
    """CommanderCore end-effector calls over the commander node's services."""

    def end_effector_commands(self) -> Dict[str, List[str]]:
        response = self._call("list_end_effector_commands", ListEndEffectorCommands,  # type: ignore[attr-defined]
                              "list end-effector commands")
        return {c.name: list(c.states) for c in response.commands}

    def set_end_effector(self, command: str, state: str, attach_object: Optional[str] = None,
                         link: Optional[str] = None, touch_links: Sequence[str] = ()) -> Tuple[bool, str]:
        fields = dict(command=_text(command, "end-effector command"), state=_text(state, "end-effector state"),
                      attach_object="" if attach_object is None else _text(attach_object, "attach_object"),
                      link=link or "", touch_links=[_text(t, "touch_links") for t in touch_links])
        # The node republishes the frame registry after every set: later lookups see the attachment.
        response = self._changing_call("set_end_effector", SetEndEffector,  # type: ignore[attr-defined]
                                       "set end-effector", **fields)
        return bool(response.switched), response.message

    def end_effector_state(self, command: str) -> EndEffectorState:
        r = self._call("get_end_effector_state", GetEndEffectorState,  # type: ignore[attr-defined]
                       "get end-effector state", command=_text(command, "end-effector command"))
        return EndEffectorState(command, r.state or None, dict(zip(r.sensor_names, (bool(s) for s in r.sensor_states),
                                                                   strict=True)),
                                float(r.stamp), tuple(r.attached))
