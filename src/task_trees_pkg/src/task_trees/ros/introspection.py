"""Tree introspection over ROS, in the py_trees_ros tradition (report section 5.5 and A.2).

Interfaces (names relative to the node, given by the caller from params):

* `<prefix>/ascii` (std_msgs/String, latched): the tree as ascii art with the status of every
  node, republished when it changes;
* `<prefix>/tip` (std_msgs/String, latched): the name of the tip (the running behaviour, or the
  last node ticked), republished when it changes;
* `<prefix>/dot` (std_srvs/Trigger): the graphviz dot text of the tree in `message`;
* `<prefix>/table` (std_srvs/Trigger): the tabulated view (node name, behaviour class,
  condition, parameters) as aligned text in `message`;
* `<prefix>/snapshot` (std_srvs/Trigger): writes <root>.dot, .png (if enabled), .txt (ascii) and
  .md (the table) into the snapshot directory; with `snapshot_max_width` (px) also <root>.svg (the
  whole tree), and <root>.png is the top part of the tree with <root>.partNN.<node>.png the
  others, each at most that wide, listed in <root>.html and <root>.md beside the table;
  `message` lists the paths as JSON.

Publishing runs in its own thread at `rate_hz` (wall clock, so it also runs while a simulated
clock is paused), never inside a tree tick. Reading the tree from that thread is read-only.
"""
from __future__ import annotations

import json
import threading
from typing import Optional

import py_trees
import rospy
from std_msgs.msg import String
from std_srvs.srv import Trigger, TriggerResponse

from arm_commander.validation.ros.callbacks import guarded_service
from task_trees.views import display, tabulate


class TreeIntrospection:
    """Latched ascii/tip topics and dot/table/snapshot services for one py_trees tree."""

    def __init__(self, tree: py_trees.trees.BehaviourTree, *, prefix: str = "~tree", rate_hz: float = 2.0,
                 snapshot_dir: str = "", snapshot_png: bool = True, snapshot_max_width: float = 0.0) -> None:
        if not (isinstance(rate_hz, (int, float)) and 0 < rate_hz <= 100):
            raise ValueError(f"introspection rate_hz must be in (0, 100], got {rate_hz!r}")
        self.tree = tree
        self.prefix = prefix.rstrip("/")
        self.period = 1.0 / float(rate_hz)
        self.snapshot_dir = snapshot_dir
        self.snapshot_png = bool(snapshot_png)
        if not (isinstance(snapshot_max_width, (int, float)) and snapshot_max_width >= 0):
            raise ValueError(f"introspection snapshot_max_width must be >= 0 px (0: one picture), "
                             f"got {snapshot_max_width!r}")
        self.snapshot_max_width = float(snapshot_max_width)
        self._ascii_pub = rospy.Publisher(f"{self.prefix}/ascii", String, queue_size=1, latch=True)
        self._tip_pub = rospy.Publisher(f"{self.prefix}/tip", String, queue_size=1, latch=True)
        self._services = [
            rospy.Service(f"{self.prefix}/dot", Trigger, self._on_dot),
            rospy.Service(f"{self.prefix}/table", Trigger, self._on_table),
            rospy.Service(f"{self.prefix}/snapshot", Trigger, self._on_snapshot),
        ]
        self._last_ascii: Optional[str] = None
        self._last_tip: Optional[str] = None
        self._snapshot_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="tree_introspection", daemon=True)
        self._thread.start()

    # -- topics ------------------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set() and not rospy.is_shutdown():
            try:
                self.publish_once()
            except Exception as exc:  # noqa: BLE001 - introspection must never take the node down
                rospy.logwarn_throttle(10.0, f"tree introspection: {type(exc).__name__}: {exc}")
            self._stop.wait(self.period)

    def publish_once(self) -> None:
        """Publish the ascii tree and the tip if they changed since the last publication."""
        root = self.tree.root
        text = display.ascii_tree(root, show_status=True)
        if text != self._last_ascii:
            self._last_ascii = text
            self._ascii_pub.publish(String(data=text))
        tip = root.tip()
        tip_name = tip.name if tip is not None else ""
        if tip_name != self._last_tip:
            self._last_tip = tip_name
            self._tip_pub.publish(String(data=tip_name))

    # -- services ----------------------------------------------------------------------------
    @guarded_service(TriggerResponse, "task server: tree dot")
    def _on_dot(self, _request) -> TriggerResponse:
        try:
            return TriggerResponse(success=True, message=display.dot_text(self.tree.root))
        except Exception as exc:  # noqa: BLE001
            return TriggerResponse(success=False, message=f"dot: {type(exc).__name__}: {exc}")

    @guarded_service(TriggerResponse, "task server: tree table")
    def _on_table(self, _request) -> TriggerResponse:
        try:
            return TriggerResponse(success=True, message=tabulate.as_text(self.tree.root))
        except Exception as exc:  # noqa: BLE001
            return TriggerResponse(success=False, message=f"table: {type(exc).__name__}: {exc}")

    @guarded_service(TriggerResponse, "task server: tree snapshot")
    def _on_snapshot(self, _request) -> TriggerResponse:
        if not self.snapshot_dir:
            return TriggerResponse(success=False, message="no snapshot directory configured (param snapshot_dir)")
        try:
            paths = self.write_snapshot()
        except Exception as exc:  # noqa: BLE001
            return TriggerResponse(success=False, message=f"snapshot into {self.snapshot_dir!r}: "
                                                          f"{type(exc).__name__}: {exc}")
        return TriggerResponse(success=True, message=json.dumps(paths, sort_keys=True))

    def write_snapshot(self, name: Optional[str] = None) -> dict:
        """Write dot/png/ascii/table files (and with a width bound svg, part PNGs and the html
        index) into the snapshot directory; the paths by key."""
        with self._snapshot_lock:
            return display.snapshot(self.tree.root, self.snapshot_dir, name, png=self.snapshot_png,
                                    max_width=self.snapshot_max_width or None)

    def shutdown(self, timeout: float = 2.0) -> None:
        self._stop.set()
        self._thread.join(timeout)
        for service in self._services:
            service.shutdown("introspection shut down")

