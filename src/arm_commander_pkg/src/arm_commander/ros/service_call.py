"""Bounded ROS service calls for the commander node.

rospy bounds ``wait_for_service`` but not the call itself: a driver that accepts the connection
and never answers (a hung dashboard client, a controller manager stuck in a switch) would block
the calling thread (a service callback, a servo session) for ever. :func:`bounded` runs a call
in a daemon worker thread and waits at most ``timeout`` wall seconds for it (a call that never
returns leaves only that daemon thread behind); :func:`call_service` is wait_for_service plus
the call within one budget.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Tuple

import rospy

__all__ = ["bounded", "call_service", "CallTimeout"]


class CallTimeout(Exception):
    """The call did not return within its timeout."""


def bounded(fn: Callable[[], Any], timeout: float, what: str = "the call") -> Any:
    """``fn()`` in a daemon worker thread; its result, or its exception re-raised; raises
    :class:`CallTimeout` naming ``what`` after ``timeout`` wall seconds."""
    box: dict = {}
    finished = threading.Event()

    def run() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller's thread
            box["error"] = exc
        finally:
            finished.set()
    threading.Thread(target=run, name=f"bounded-call {what}"[:60], daemon=True).start()
    if not finished.wait(max(0.0, timeout)):
        raise CallTimeout(f"{what} did not answer within {timeout:g} s")
    if "error" in box:
        raise box["error"]
    return box.get("value")


def call_service(name: str, service_class, request: Any = None, timeout: float = 5.0,
                 what: str = "") -> Tuple[Any, str]:
    """Call the service ``name`` (resolved) with ``request`` (None: no arguments), waiting for it
    and for its answer within ``timeout`` wall seconds in all: (response, "") or (None, why it
    failed, naming the service)."""
    resolved = rospy.resolve_name(name)
    label = f"{what} ({resolved})" if what else resolved
    deadline = time.monotonic() + timeout
    try:
        rospy.wait_for_service(resolved, timeout=max(0.1, timeout))
    except rospy.ROSException:
        return None, f"the service {label} is not available (waited {timeout:g} s)"
    proxy = rospy.ServiceProxy(resolved, service_class)
    try:
        response = bounded(lambda: proxy() if request is None else proxy(request),
                           max(0.1, deadline - time.monotonic()), f"the service {label}")
    except CallTimeout as exc:
        return None, f"{exc} (timeout {timeout:g} s)"
    except (rospy.ServiceException, rospy.ROSException) as exc:
        return None, f"the service {label} failed: {exc}"
    finally:
        proxy.close()
    return response, ""
