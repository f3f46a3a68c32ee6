"""The published arm_commander's names on our GeneralCommander (one place, no duplicated code).

* :func:`published_keywords`: a decorator mapping a published keyword name to ours
  (``pose_in_frame(query_link=...)`` -> ``link_name``). Passing both names is a TypeError naming
  them; the published names show in the wrapped method's signature (``help()``).
* :class:`ControllerState`: the published enum of ``controller_select``.
* :func:`echo`: what every ``print=True`` flag does: the text on stdout (as the published
  ``rospy.loginfo`` did) and in the log.
* :data:`logger`: the published module's ``logger`` (``from arm_commander.commander_moveit import
  GeneralCommander, logger``), re-exported by ``arm_commander.api.general_commander``.
* :data:`CORE_FACTORIES` and :func:`core_for_robot`: ``GeneralCommander('panda_arm')``. The API
  layer imports no core (layer rule), so the cores' ``for_robot`` factories are named here as
  ``module:attr`` data and loaded on use, as configs name their plug-ins.
"""
from __future__ import annotations

import enum
import functools
import inspect
import logging
import sys
from typing import Any, Callable, Dict, Optional, TypeVar

from arm_commander.validation.imports import import_spec

__all__ = ["published_keywords", "ControllerState", "echo", "logger", "LOGGER_NAME", "CORE_FACTORIES", "core_for_robot",
           "GeneralCommanderFactory"]

_log = logging.getLogger("arm_commander.api")
F = TypeVar("F", bound=Callable[..., Any])


def published_keywords(**aliases: str) -> Callable[[F], F]:
    """Decorator: accept each ``published=ours`` keyword alias of the wrapped function.

    A call with the published keyword is passed on with our keyword; a call giving both raises
    TypeError naming both. Positional calls are untouched (the positional orders are the same).
    """
    def wrap(fn: F) -> F:
        sig = inspect.signature(fn)
        for published, ours in aliases.items():
            if ours not in sig.parameters or published in sig.parameters:
                raise TypeError(f"{fn.__qualname__}: cannot alias {published!r} to {ours!r}")

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            for published, ours in aliases.items():
                if published in kwargs:
                    if ours in kwargs:
                        raise TypeError(f"{fn.__qualname__}() got both {published!r} (the published arm_commander's "
                                        f"name) and {ours!r} (ours) for the same argument; pass one of them")
                    kwargs[ours] = kwargs.pop(published)
            return fn(*args, **kwargs)

        params = [p for p in sig.parameters.values() if p.kind is not p.VAR_KEYWORD]
        extra = [inspect.Parameter(pub, inspect.Parameter.KEYWORD_ONLY, default=None) for pub in aliases]
        var_kw = [p for p in sig.parameters.values() if p.kind is p.VAR_KEYWORD]
        wrapper.__signature__ = sig.replace(parameters=params + extra + var_kw)  # type: ignore[attr-defined]
        wrapper.published_keywords = dict(aliases)  # type: ignore[attr-defined]
        return wrapper  # type: ignore[return-value]
    return wrap


class ControllerState(enum.Enum):
    """The driver controller ``controller_select`` makes the running one (published values)."""

    TRAJECTORY = 0
    SERVO = 1


def echo(text: Any) -> None:
    """Show ``text`` on stdout (flushed) and log it at INFO: the ``print=True`` flags."""
    line = str(text)
    sys.stdout.write(line + "\n")
    sys.stdout.flush()
    _log.info("%s", line)


#: The name of the application logger the published module exported as ``logger``.
LOGGER_NAME = "arm_commander.app"


def _app_logger() -> logging.Logger:
    """The logger programs ported from the published package log with: INFO and above on stderr
    (one stream handler, added once), as the published ``logger`` showed them."""
    the_logger = logging.getLogger(LOGGER_NAME)
    if the_logger.level == logging.NOTSET:
        the_logger.setLevel(logging.INFO)
    if not any(getattr(h, "_arm_commander_app", False) for h in the_logger.handlers):
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("[%(levelname)s] %(asctime)s %(message)s", "%H:%M:%S"))
        handler._arm_commander_app = True  # type: ignore[attr-defined]
        the_logger.addHandler(handler)
        the_logger.propagate = False   # shown once, not again by a root handler
    return the_logger


logger = _app_logger()


#: Which core ``GeneralCommander(<robot name>, core=...)`` builds: ``module:attr`` of a factory
#: ``factory(robot_name, **options) -> CommanderCore``. "ros" is the default (the published class
#: is a ROS client).
CORE_FACTORIES: Dict[str, str] = {
    "ros": "arm_commander.ros.client_core:RosCore.for_robot",
    "inprocess": "arm_commander.inprocess.core:InProcessCore.for_robot",
}


def core_for_robot(robot_name: str, kind: str = "ros", options: Optional[Dict[str, Any]] = None) -> Any:
    """A new core of ``kind`` for the robot config named ``robot_name`` (a config file's name, its
    ``robot_name`` or one of its ``moveit_group_names``). ValueError naming the kind or the name
    (with the known robot names) when there is no such core or robot."""
    if kind not in CORE_FACTORIES:
        raise ValueError(f"core_kind: {kind!r} is not a core kind (known: {', '.join(sorted(CORE_FACTORIES))})")
    factory = import_spec(CORE_FACTORIES[kind], f"{kind} core factory")
    return factory(robot_name, **dict(options or {}))


class GeneralCommanderFactory:
    """The published factory (phased out there too): one GeneralCommander per robot name.
    ``GeneralCommanderFactory.get_object('panda_arm')`` warns and returns the shared commander."""

    object_store: Dict[str, Any] = {}

    @staticmethod
    def get_object(moveit_group_name: str, fixed_frame: Optional[str] = None, **options: Any) -> Any:
        """The commander of ``moveit_group_name`` (created on first use with ``options``:
        the keywords of GeneralCommander)."""
        from arm_commander.api.general_commander import GeneralCommander  # here: that module imports this one

        _log.warning("GeneralCommanderFactory is phased out: construct GeneralCommander(%r) directly",
                     moveit_group_name)
        store = GeneralCommanderFactory.object_store
        if moveit_group_name not in store:
            store[moveit_group_name] = GeneralCommander(moveit_group_name, fixed_frame, **options)
        return store[moveit_group_name]
