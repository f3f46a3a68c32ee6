"""Bad requests to the commander's services (frames, kinematics, named poses, scene) for the
fuzz rostest. Each request is invalid by construction (an unknown or empty name, a non-finite
or far-out number, a bad quaternion, a wrong length, a duplicate, a bad path or enum code), so
an accepted one is a hole; keys are the service names relative to the commander namespace.
"""
from __future__ import annotations

from typing import Any, Callable, Dict, List, Tuple

from arm_commander_pkg.msg import CustomFrame, NamedPose, SceneObject
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion

from fuzz_cases_move import Ctx
from fuzz_values import BAD_CODES_U8, HUGE_STRING, bad_quaternions, read_paths, unknown_names, write_paths

Request = Tuple[str, Dict[str, Any], Tuple[str, ...]]   # label, request fields, hints


def bad_pose(ctx: Ctx, frame: str = "") -> Tuple[PoseStamped, str, Tuple[str, ...]]:
    """A stamped pose that is bad by its position, its quaternion or its frame."""
    p = ctx.picker
    ps = PoseStamped()
    ps.header.frame_id = frame
    ps.pose.orientation = Quaternion(0.0, 0.0, 0.0, 1.0)
    ps.pose.position = Point(0.5, 0.0, 0.5)
    kind = p.rng.randrange(3)
    if kind == 0:
        ps.pose.position = Point(p.number(), p.number(), p.number())
        return ps, "position", ("position", "finite", "workspace", "reach", "bound", "outside")
    if kind == 1:
        ps.pose.orientation = Quaternion(*p.one(bad_quaternions()))
        return ps, "quaternion", ("quaternion", "orientation")
    ps.header.frame_id = p.one(unknown_names("frame"))
    return ps, "frame", ("frame", ps.header.frame_id[:12])


def _names(ctx: Ctx, tag: str) -> List[str]:
    return unknown_names(tag) + ["", " ", HUGE_STRING[:100_000]]


def frame_requests(ctx: Ctx, n: int) -> Dict[str, List[Request]]:
    """frames/add, get_pose, remove, set_cell_frame, update."""
    p = ctx.picker
    out: Dict[str, List[Request]] = {k: [] for k in ("frames/add", "frames/get_pose", "frames/remove",
                                                     "frames/set_cell_frame", "frames/update")}
    reserved = ctx.cell_frames[:4] + ["world"]
    for i in range(n):
        pose, what, hints = bad_pose(ctx)
        name = f"fuzz_frame_{i}" if i % 3 else p.one(reserved + _names(ctx, "frame"))
        out["frames/add"].append((f"add {what} name={p.describe(name)}", {"frame": CustomFrame(name=name, pose=pose)},
                                  hints + (name[:12] or "name",)))
        frame = p.one(_names(ctx, "frame"))
        out["frames/get_pose"].append((f"get {p.describe(frame)}", {"frame": frame}, ("frame", frame[:12] or "empty")))
        ref = p.one(unknown_names("ref"))
        out["frames/get_pose"].append((f"get ref {p.describe(ref)}", {"frame": p.one(reserved), "reference_frame": ref},
                                       ("frame", ref[:12])))
        joints = p.bad_vector(len(ctx.joint_names))
        out["frames/get_pose"].append((f"get joints {p.describe(joints)}",
                                       {"frame": p.one(reserved), "joint_positions": joints},
                                       ("joint", "position", "length", "values")))
        gone = p.one(_names(ctx, "frame") + ["world"] + ctx.cell_frames[:3])
        out["frames/remove"].append((f"remove {p.describe(gone)}", {"name": gone},
                                     ("frame", gone[:12] or "empty", "name")))
        cell = p.one(ctx.cell_frames or ["world"]) if i % 2 else p.one(_names(ctx, "cell"))
        pose, what, hints = bad_pose(ctx)
        if cell in ctx.cell_frames and what == "frame" and i % 4 == 1:
            pose.pose.position = Point(1e6, 0.0, 0.0)
            pose.header.frame_id = ""
            hints = ("position", "workspace", "bound", "outside", "1e+06", "1000000")
        elif cell not in ctx.cell_frames:
            hints = ("frame", "cell", cell[:12] or "empty")
        out["frames/set_cell_frame"].append((f"set {p.describe(cell)} {what}", {"name": cell, "pose": pose}, hints))
        upd = dict(name=p.one(["fuzz_anchor"] * 3 + _names(ctx, "custom")), set_pose=True, pose=bad_pose(ctx)[0].pose,
                   parent_frame=p.one(["", "fuzz_anchor", "fuzz_no_such_parent"]))
        if upd["name"] == "fuzz_anchor" and upd["parent_frame"] == "":
            upd["pose"].orientation = Quaternion(0.0, 0.0, 0.0, 0.0)
        out["frames/update"].append((f"update {p.describe(upd['name'])} parent={upd['parent_frame']}", upd,
                                     ("frame", "parent", "quaternion", "position", "cycle", "itself", "finite",
                                      upd["name"][:12] or "empty")))
    return out


def kinematics_requests(ctx: Ctx, n: int) -> Dict[str, List[Request]]:
    """compute_fk, compute_ik, check_state_validity."""
    p = ctx.picker
    out: Dict[str, List[Request]] = {"kinematics/compute_fk": [], "kinematics/compute_ik": [],
                                     "kinematics/check_state_validity": []}
    for i in range(n):
        names, positions, hints = _bad_joint_request(ctx, i)
        fk = {"joint_names": names, "positions": positions}
        if i % 5 == 4:
            fk = {"link": p.one(unknown_names("link"))} if i % 2 else {"frame": p.one(unknown_names("frame"))}
            hints = ("link", "frame", next(iter(fk.values()))[:12])
        out["kinematics/compute_fk"].append((f"fk {i}", fk, hints))
        out["kinematics/check_state_validity"].append((f"validity {i}", {"joint_names": names, "positions": positions},
                                                       _bad_joint_request(ctx, i)[2]))
        pose, what, hints = bad_pose(ctx)
        ik: Dict[str, Any] = {"pose": pose}
        if i % 4 == 3:
            pose.pose.position = Point(*ctx.ee_position)
            pose.pose.orientation = Quaternion(*ctx.ee_quaternion)
            pose.header.frame_id = ""
            if i % 8 == 3:
                ik["link"] = p.one(unknown_names("link"))
                hints = ("link", ik["link"][:12])
            else:
                ik["seed"] = p.bad_vector(len(ctx.joint_names))
                hints = ("seed", "length", "finite", "values")
        out["kinematics/compute_ik"].append((f"ik {i} {what}", ik, hints))
    return out


def _bad_joint_request(ctx: Ctx, i: int) -> Tuple[List[str], List[float], Tuple[str, ...]]:
    p = ctx.picker
    names = list(ctx.joint_names)
    kind = i % 4
    if kind == 0:
        return [], p.bad_vector(len(names)), ("position", "joint", "length", "finite", "values")
    if kind == 1:
        names[1] = names[0]
        return names, list(ctx.q), (names[0], "more than once", "duplicate")
    if kind == 2:
        names[2] = p.one(unknown_names("joint"))
        return names, list(ctx.q), ("joint", names[2][:12], "unknown")
    return names, list(ctx.q)[: p.one((1, 5))] + ([] if i % 8 else [0.0] * 3), ("position", "joint", "length")


def named_pose_requests(ctx: Ctx, n: int) -> Dict[str, List[Request]]:
    """named_poses/add, remove, save, load (paths outside the allowed dirs, special files)."""
    p = ctx.picker
    out: Dict[str, List[Request]] = {"named_poses/add": [], "named_poses/remove": [], "named_poses/save": [],
                                     "named_poses/load": []}
    for i in range(n):
        names, positions, hints = _bad_joint_request(ctx, i)
        if i % 4 == 0 and i % 8:
            names = []
        if not positions:
            positions = [float("nan")]   # empty positions would mean "the current ones": a valid add
        name = f"fuzz_pose_{i}" if i % 3 else p.one(["", " ", "x" * 5000, "a\nb: [1]", "home"])
        if name == "home":
            names, positions, hints = list(ctx.joint_names), list(ctx.q), ("home", "exists", "overwrite")
        out["named_poses/add"].append((f"add {p.describe(name)}",
                                       {"pose": NamedPose(name=name, joint_names=names, positions=positions)},
                                       hints + ((name[:12] or "name",) if name != "home" else ())))
        gone = p.one(_names(ctx, "pose"))
        out["named_poses/remove"].append((f"remove {p.describe(gone)}", {"name": gone}, ("pose", gone[:12] or "name")))
    for path in write_paths(ctx.decoy_dir):
        hint = ("path", path[:12] or "empty", "directory", "allowed", "file")
        out["named_poses/save"].append((f"save {path[:40]!r}", {"path": path}, hint))
    for path in read_paths(ctx.decoy_dir):
        hint = ("path", path[:12] or "empty", "directory", "allowed", "file")
        for replace in (True, False):
            out["named_poses/load"].append((f"load {path[:40]!r} replace={replace}", {"path": path, "replace": replace},
                                            hint))
    return out


def scene_requests(ctx: Ctx, n: int) -> Dict[str, List[Request]]:
    """scene/add_object, attach, detach, get, move, remove, set_workspace_walls."""
    p = ctx.picker
    out: Dict[str, List[Request]] = {k: [] for k in (
        "scene/add_object", "scene/attach_object", "scene/detach_object", "scene/get_object", "scene/move_object",
        "scene/remove_object", "scene/set_workspace_walls")}
    for i in range(n):
        out["scene/add_object"].append(_bad_object(ctx, i))
        obj = p.one(ctx.cell_objects or ["fuzz"])
        unknown = p.one(_names(ctx, "object"))
        if i % 2:
            out["scene/attach_object"].append((f"attach {p.describe(unknown)}", {"name": unknown},
                                               ("object", unknown[:12] or "name")))
        else:
            link = p.one(unknown_names("link"))
            out["scene/attach_object"].append((f"attach {obj} to {p.describe(link)}", {"name": obj, "link": link},
                                               ("link", link[:12], obj)))
        out["scene/detach_object"].append((f"detach {p.describe(unknown)}", {"name": unknown},
                                           ("object", unknown[:12] or "name", "attached")))
        out["scene/detach_object"].append((f"detach unattached {obj}", {"name": obj}, ("attached", obj)))
        out["scene/get_object"].append((f"get {p.describe(unknown)}", {"name": unknown},
                                        ("object", unknown[:12] or "name")))
        frame = p.one(unknown_names("frame"))
        out["scene/get_object"].append((f"get {obj} in {p.describe(frame)}", {"name": obj, "frame": frame},
                                        ("frame", frame[:12])))
        pose, what, hints = bad_pose(ctx)
        target = obj if i % 2 else unknown
        out["scene/move_object"].append((f"move {p.describe(target)} {what}", {"name": target, "pose": pose},
                                         hints if target == obj else ("object", target[:12] or "name")))
        out["scene/remove_object"].append((f"remove {p.describe(unknown)}", {"name": unknown},
                                           ("object", unknown[:12] or "name")))
        lo, hi = _bad_box(ctx, i)
        out["scene/set_workspace_walls"].append((f"walls {p.describe(lo)} {p.describe(hi)}",
                                                 {"minimum": lo, "maximum": hi}, ("minimum", "maximum", "wall")))
    return out


def end_effector_requests(ctx: Ctx, n: int) -> Dict[str, List[Request]]:
    """end_effector/set and get_state: commands the rig's robot config does not have (it has none).
    Chosen in turn, not drawn: the seeded stream of the other interfaces' cases stays as it was."""
    p = ctx.picker
    out: Dict[str, List[Request]] = {"end_effector/set": [], "end_effector/get_state": []}
    commands, objects = _names(ctx, "command"), ctx.cell_objects or ["fuzz"]
    for i in range(n):
        command = commands[i % len(commands)]
        hints = ("command", command[:12] or "empty")   # unknown, or refused by the string bounds
        out["end_effector/set"].append((f"set {p.describe(command)}", {"command": command, "state": "on"}, hints))
        obj = objects[i % len(objects)]
        out["end_effector/set"].append((f"set {p.describe(command)} attaching {obj}",
                                        {"command": command, "state": "on", "attach_object": obj}, hints))
        out["end_effector/get_state"].append((f"get {p.describe(command)}", {"command": command}, hints))
    return out


def _bad_box(ctx: Ctx, i: int) -> Tuple[List[float], List[float]]:
    p = ctx.picker
    if i % 3 == 0:
        return [1.0, 1.0, 1.0], [-1.0, -1.0, -1.0]
    if i % 3 == 1:
        return p.bad_vector(3), [1.0, 1.0, 1.0]
    return [-1.0, -1.0, 0.0], p.bad_vector(3)


def _bad_object(ctx: Ctx, i: int) -> Request:
    p = ctx.picker
    pose = PoseStamped(pose=Pose(position=Point(5.0, 5.0, 5.0), orientation=Quaternion(0, 0, 0, 1)))
    obj = SceneObject(name=f"fuzz_object_{i}", type=SceneObject.BOX, dimensions=[0.1, 0.1, 0.1], pose=pose)
    kind = i % 6
    if kind == 0:
        obj.type = p.one((0,) + BAD_CODES_U8)
        hints: Tuple[str, ...] = ("type", str(obj.type))
    elif kind == 1:
        obj.dimensions = p.one((p.bad_vector(3), [-0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [], [0.1] * 7))
        hints = ("dimension", "size")
    elif kind == 2:
        obj.type = SceneObject.MESH
        obj.mesh_path = p.one(read_paths(ctx.decoy_dir) + ["package://no_such_pkg/x.stl", ""])
        obj.mesh_scale = p.one(([], [], [float("nan")] * 3, [-1.0, 1.0, 1.0], [1.0]))
        hints = ("mesh", "path", "scale", "file", obj.mesh_path[:12] or "empty")
    elif kind == 3:
        obj.pose, _what, hints = bad_pose(ctx)
    elif kind == 4:
        obj.name = p.one(_names(ctx, "object")[3:] + ctx.cell_objects[:3])
        obj.dimensions = p.bad_vector(3)
        hints = ("dimension", "size", "name", "exists", obj.name[:12] or "empty")
    else:
        obj.name = p.one(["", " ", "x" * 100_000] + ctx.cell_objects[:3])
        hints = ("name", "exists", "already", obj.name[:12] or "empty")
    return f"add {obj.name[:20]} kind {kind}", {"object": obj}, hints


def commander_requests(ctx: Ctx, n: int) -> Dict[str, List[Request]]:
    """All the commander's service requests, keyed by the name relative to its namespace."""
    out: Dict[str, List[Request]] = {}
    for make in (frame_requests, kinematics_requests, named_pose_requests, scene_requests, end_effector_requests):
        out.update(make(ctx, n))
    return out


REQUEST_MAKERS: Dict[str, Callable[[Ctx, int], Dict[str, List[Request]]]] = {"commander": commander_requests}
