"""Our stand-ins for control_msgs, ur_msgs, ur_dashboard_msgs, controller_manager_msgs, moveit_msgs and
object_recognition_msgs are
wire-compatible with ROS Noetic's: every type's md5sum equals the one upstream's generated code
carries, so a real ur_robot_driver (or any Noetic node) talks to our nodes and vice versa.

REFERENCE holds, for each type, the expected md5sum and where it was found. Most values appear in
public code generated from the upstream packages (rosserial ros_lib headers' getMD5(), gennodejs'
md5sum(), genlisp/geneus md5sum forms and similar); the ``found`` text names the generator and the
type. md5sums ignore comments and type names of the enclosing message, so a value published for
another type with a character-identical definition is just as good; those entries say so.

DERIVED lists the few types for which no published value could be found: their expected value was
computed with genmsg from the upstream definition (the release named in ``found``). The same
computation reproduces the published values of the older definitions of those types (see the
comments there), which is the check that the derivation itself is right.
No ROS master is needed; the generated Python classes come from devel/ (scripts/with-env.sh).
"""
import importlib
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("control_msgs", "ur_msgs", "ur_dashboard_msgs", "controller_manager_msgs", "moveit_msgs",
            "object_recognition_msgs")
ACTION_PARTS = ("Action", "ActionGoal", "ActionResult", "ActionFeedback", "Goal", "Result", "Feedback")
EMPTY = "d41d8cd98f00b204e9800998ecf8427e"  # md5 of the empty text: every empty request

ROSSERIAL = "rosserial ros_lib header getMD5()"
ROSJAVA = "rosjava @MessageMetadata md5sum"
NODEJS = "gennodejs md5sum()"
LISP = "genlisp roslisp-msg-protocol:md5sum"
EUS = "geneus :md5sum-"

_BY_PACKAGE = {
    # control_msgs 1.5.2 (kinetic-devel branch, the Noetic release)
    "control_msgs": {
        "FollowJointTrajectoryAction": ("bc4f9b743838566551c0390c65f1a248", f"{ROSSERIAL}, PhaROS rosMd5Sum"),
        "FollowJointTrajectoryActionGoal": ("cff5c1d533bf2f82dd0138d57f4304bb", f"{ROSSERIAL}, Elixir md5sum"),
        "FollowJointTrajectoryActionResult": ("c4fb3b000dc9da4fd99699380efcc5d9", f"{ROSSERIAL}, Elixir md5sum"),
        "FollowJointTrajectoryActionFeedback": ("d8920dc4eae9fc107e00999cce4be641", f"{ROSSERIAL}, Elixir"),
        "FollowJointTrajectoryGoal": ("69636787b6ecbde4d61d711979bc7ecb", f"{ROSSERIAL}, C# MD5Sum()"),
        "FollowJointTrajectoryResult": ("493383b18409bfb604b4e26c676401d2", f"{ROSSERIAL}, {LISP}"),
        "FollowJointTrajectoryFeedback": ("10817c60c2486ef6b33e97dcd87f4474", f"{ROSSERIAL}"),
        "GripperCommandAction": ("950b2a6ebe831f5d4f4ceaba3d8be01e", f"{ROSSERIAL}, PhaROS"),
        "GripperCommandActionGoal": ("aa581f648a35ed681db2ec0bf7a82bea", f"{ROSSERIAL}, Elixir"),
        "GripperCommandActionResult": ("143702cb2df0f163c5283cedc5efc6b6", f"{ROSSERIAL}, Elixir"),
        "GripperCommandActionFeedback": ("653dff30c045f5e6ff3feb3409f4558d", f"{ROSSERIAL}, Elixir"),
        "GripperCommandGoal": ("86fd82f4ddc48a4cb6856cfa69217e43", f"{ROSSERIAL}, Elixir"),
        "GripperCommandResult": ("e4cbff56d3562bcf113da5a5adeef91f", f"{ROSSERIAL}, Elixir"),
        "GripperCommandFeedback": ("e4cbff56d3562bcf113da5a5adeef91f", f"{LISP} GripperCommandFeedback"),
        "GripperCommand": ("680acaff79486f017132a7f198d40f08", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "JointTolerance": ("f544fe9c16cf04547e135dd6063ff5be", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "JointTrajectoryControllerState": ("10817c60c2486ef6b33e97dcd87f4474", f"{EUS}, {LISP}, Swift"),
        "QueryTrajectoryState": ("ec93cdecbd8062d761aa52b7c90cd44b", f"{EUS} control_msgs::QueryTrajectoryState"),
        "QueryTrajectoryStateRequest": ("556a4fb76023a469987922359d08a844", f"{ROSSERIAL} QUERYTRAJECTORYSTATE"),
        "QueryTrajectoryStateResponse": ("1f1a6554ad060f44d013e71868403c1a", f"{ROSSERIAL}, {NODEJS}"),
    },
    # ur_msgs 1.3.4 (melodic-devel branch, the Noetic release)
    "ur_msgs": {
        # Analog/IOStates: published values exist only for the older definitions, which genmsg here
        # reproduces: without `domain` 341541c8828d055b6dcc443d40207a7d / 0a5c7b73e3189e9a2caf8583d1bae2e2
        # (rosserial, geneus), 1.3.0-1.3.1 (VOLTAGE=0, CURRENT=1) f41c08a810adf63713aec88712cd553d /
        # 3033784e7041da89491b97cc4c1105b5 (geneus, genlisp, gennodejs). 1.3.2 swapped the constants.
        "Analog": ("6be678008703fe11fbea12281a3d6d23", "derived: ur_msgs 1.3.4 msg/Analog.msg (CURRENT=0, VOLTAGE=1)"),
        "IOStates": ("b341cc0bc3ea976e9cacf81c26adeb88", "derived: ur_msgs 1.3.4 msg/IOStates.msg over that Analog"),
        "Digital": ("83707be3fa18d2ffe57381ea034aa262", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "MasterboardDataMsg": ("807af5dc427082b111fa23d1fd2cd585", f"{NODEJS}, {EUS}, {LISP}"),
        "RobotModeDataMsg": ("867308ca39e2cc0644b50db27deb661f", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "RobotStateRTMsg": ("ce6feddd3ccb4ca7dbcd0ff105b603c7", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "ToolDataMsg": ("404fc266f37d89f75b372d12fa94a122", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "SetIO": ("e1b580ccf43a938f2efbbb98bbe3e277", f"{NODEJS} ur_msgs/SetIO, {EUS}"),
        "SetIORequest": ("85200c86fbe60ea3e047bae3d6574bfd", f"{NODEJS} ur_msgs/SetIORequest"),
        "SetIOResponse": ("358e233cde0c8a8bcfea4ce193f8fc15", f"{NODEJS} SetPayloadResponse (same `bool success`)"),
        "SetPayload": ("3e3a97c1edb6d0acdd0d0c9e9e4a538a", f"{NODEJS} ur_msgs/SetPayload, {EUS}"),
        "SetPayloadRequest": ("6a2cd594b640cc49946d268b22a837bd", f"{NODEJS}, {ROSSERIAL} SETPAYLOAD"),
        "SetPayloadResponse": ("358e233cde0c8a8bcfea4ce193f8fc15", f"{NODEJS} ur_msgs/SetPayloadResponse"),
        "SetSpeedSliderFraction": ("172aeb6c49379a44cf68480fa5bfad3c", f"{NODEJS}, {EUS}"),
        "SetSpeedSliderFractionRequest": ("64134244ab4dfc72a3406fe06d580274", f"{NODEJS}, {ROSSERIAL}"),
        "SetSpeedSliderFractionResponse": ("358e233cde0c8a8bcfea4ce193f8fc15",
                                           f"{NODEJS} SetPayloadResponse (same `bool success`)"),
    },
    # ur_dashboard_msgs 2.1.x (Universal_Robots_ROS_Driver; definitions unchanged 2.1.0-2.4.1)
    "ur_dashboard_msgs": {
        "SetModeAction": ("7048f11efd68ac8c7a2750e444f501df", "derived: SetMode.action since 2.1.0"),
        "SetModeActionGoal": ("0012d5645be9adc78c7732326d965640", "derived: SetMode.action since 2.1.0"),
        "SetModeActionResult": ("1471476fb0fc7d1ce25819ffcafc3f6d",
                                f"{ROSSERIAL} yocs_msgs/DockingInteractorActionResult (same Result fields)"),
        "SetModeActionFeedback": ("831678737b3029b95af045136cbfc40f", "derived: SetMode.action since 2.1.0"),
        "SetModeGoal": ("a32b63f0e8a660b2b96916617d699c39", "derived: SetMode.action since 2.1.0"),
        "SetModeResult": ("937c9679a518e3a18d831e57125ea522",
                          f"{NODEJS} spot_msgs/SetLocomotionResponse, std_srvs/TriggerResponse (same fields)"),
        "SetModeFeedback": ("d48caaba06f88e6be0ba90bf29940534", "derived: SetMode.action since 2.1.0"),
        "ProgramState": ("0cf2a8b9397741f9e4ac8b71fd354966", f"{ROSSERIAL}, {LISP}, {EUS}"),
        "RobotMode": ("73b72d58742c4889c47118411b03a3b4", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "SafetyMode": ("5da08725a63d4237bad689481131a84b", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "AddToLog": ("2054bf354d51f4d6a4dce330cf7bb805", f"{NODEJS} ur_dashboard_msgs/AddToLog, {EUS}"),
        "AddToLogRequest": ("5f003d6bcc824cbd51361d66d8e4f76c", f"{NODEJS}, {LISP} (same `string message`)"),
        "AddToLogResponse": ("65799ee96af2388b8938f25b419f5c8d", f"{NODEJS} AddToLogResponse"),
        "GetLoadedProgram": ("0193dad3cdb834b9f37e420a88468ebe", f"{EUS}, {LISP}"),
        "GetLoadedProgramRequest": (EMPTY, "md5 of the empty definition"),
        "GetLoadedProgramResponse": ("0193dad3cdb834b9f37e420a88468ebe", f"{NODEJS}, {ROSSERIAL}"),
        "GetProgramState": ("522d35a6f2ebd9702cb1e33489e1aa96", f"{EUS}, {LISP}"),
        "GetProgramStateRequest": (EMPTY, "md5 of the empty definition"),
        "GetProgramStateResponse": ("522d35a6f2ebd9702cb1e33489e1aa96", f"{NODEJS}, {ROSSERIAL}"),
        "GetRobotMode": ("ef94c03da2e53bb8c576236bb003fe8a", f"{EUS}, {LISP}"),
        "GetRobotModeRequest": (EMPTY, "md5 of the empty definition"),
        "GetRobotModeResponse": ("ef94c03da2e53bb8c576236bb003fe8a", f"{NODEJS}, {ROSSERIAL}"),
        "GetSafetyMode": ("42900ff79a0c74f885536dc5add71b7e", f"{EUS}, {LISP}"),
        "GetSafetyModeRequest": (EMPTY, "md5 of the empty definition"),
        "GetSafetyModeResponse": ("42900ff79a0c74f885536dc5add71b7e", f"{NODEJS}, {ROSSERIAL}"),
        "IsInRemoteControl": ("032fdd19f824627299e7ba024ba3c0bc", f"{EUS}, {LISP}"),
        "IsInRemoteControlRequest": (EMPTY, "md5 of the empty definition"),
        "IsInRemoteControlResponse": ("032fdd19f824627299e7ba024ba3c0bc", f"{NODEJS}"),
        "IsProgramRunning": ("290f0cb02c3a44353957f0a92f954209", f"{EUS}, {LISP}"),
        "IsProgramRunningRequest": (EMPTY, "md5 of the empty definition"),
        "IsProgramRunningResponse": ("290f0cb02c3a44353957f0a92f954209", f"{NODEJS}, {ROSSERIAL}"),
        "IsProgramSaved": ("e922e4e4f5e4157c23417860c8b2336a", f"{EUS}, {LISP}"),
        "IsProgramSavedRequest": (EMPTY, "md5 of the empty definition"),
        "IsProgramSavedResponse": ("e922e4e4f5e4157c23417860c8b2336a", f"{NODEJS}, {ROSSERIAL}"),
        "Load": ("abbee7d5c683c0b3af261ba331da1fbb", f"{EUS}, {LISP}"),
        "LoadRequest": ("030824f52a0628ead956fb9d67e66ae9", f"{ROSSERIAL} LOAD request (`string filename`)"),
        "LoadResponse": ("65799ee96af2388b8938f25b419f5c8d", f"{ROSSERIAL} POPUP response (same fields)"),
        "Popup": ("2054bf354d51f4d6a4dce330cf7bb805", f"{EUS} ur_dashboard_msgs::Popup, {LISP}"),
        "PopupRequest": ("5f003d6bcc824cbd51361d66d8e4f76c", f"{NODEJS}, {LISP} (same `string message`)"),
        "PopupResponse": ("65799ee96af2388b8938f25b419f5c8d", f"{ROSSERIAL} POPUP response"),
        "RawRequest": ("3f9d6cecb9ae062492929b790df89058", f"{EUS}, {LISP}"),
        "RawRequestRequest": ("6490a46152f373285fe18f491ed93702", f"{ROSSERIAL} RAWREQUEST request"),
        "RawRequestResponse": ("d7e708f879c94bb931716d8f4f130f30", f"{ROSSERIAL} RAWREQUEST response"),
    },
    # controller_manager_msgs 0.20.0 (ros_control noetic-devel)
    "controller_manager_msgs": {
        "ControllerState": ("aeb6b261d97793ab74099a3740245272", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "ControllerStatistics": ("697780c372c8d8597a1436d0e2ad3ba8", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "ControllersStatistics": ("a154c347736773e3700d1719105df29d", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "HardwareInterfaceResources": ("f25b55cbf1d1f76e82e5ec9e83f76258", f"{ROSSERIAL}, {NODEJS}, {EUS}"),
        "ListControllerTypes": ("c1d4cd11aefa9f97ba4aeb5b33987f4e", f"{EUS}, {LISP}"),
        "ListControllerTypesRequest": (EMPTY, "md5 of the empty definition"),
        "ListControllerTypesResponse": ("c1d4cd11aefa9f97ba4aeb5b33987f4e", f"{NODEJS}, {ROSSERIAL}"),
        "ListControllers": ("1341feb2e63fa791f855565d0da950d8", "Elixir md5sum"),
        "ListControllersRequest": (EMPTY, "md5 of the empty definition"),
        "ListControllersResponse": ("1341feb2e63fa791f855565d0da950d8", f"{NODEJS}, {ROSSERIAL}"),
        "LoadController": ("647e5c54b8d6468952d8d31f1efe96c0", f"{EUS}, {LISP}"),
        "LoadControllerRequest": ("c1f3d28f1b044c871e6eff2e9fc3c667", f"{NODEJS} (same `string name`)"),
        "LoadControllerResponse": ("6f6da3883749771fac40d6deb24a8c02",
                                   f"{ROSSERIAL} RELOADCONTROLLERLIBRARIES response (same `bool ok`)"),
        "ReloadControllerLibraries": ("40e8c411fd1797d2e2c486018f846040", f"{NODEJS}, {EUS}"),
        "ReloadControllerLibrariesRequest": ("18442b59be9479097f11c543bddbac62", f"{NODEJS}, {ROSSERIAL}"),
        "ReloadControllerLibrariesResponse": ("6f6da3883749771fac40d6deb24a8c02", f"{ROSSERIAL}"),
        "SwitchController": ("b29a7abc673b2c54c14b54e50f8d06a5", f"{NODEJS}, {EUS}"),
        "SwitchControllerRequest": ("36d99a977432b71d4bf16ce5847949d7", f"{NODEJS}, {ROSSERIAL}"),
        "SwitchControllerResponse": ("6f6da3883749771fac40d6deb24a8c02", f"{ROSSERIAL} (same `bool ok`)"),
        "UnloadController": ("647e5c54b8d6468952d8d31f1efe96c0", f"{EUS}, {LISP}"),
        "UnloadControllerRequest": ("c1f3d28f1b044c871e6eff2e9fc3c667", f"{NODEJS} (same `string name`)"),
        "UnloadControllerResponse": ("6f6da3883749771fac40d6deb24a8c02", f"{ROSSERIAL} (same `bool ok`)"),
    },
    # moveit_msgs 0.11.4 (master branch, the Noetic release): the path-constraint types and the error codes
    "moveit_msgs": {
        "BoundingVolume": ("22db94010f39e9198032cb4a1aeda26e", f"{ROSSERIAL}, {NODEJS}, {EUS}, {LISP}"),
        "Constraints": ("cfd22a10c51e0dc2b28d98772d2b55d5", "rosjava @MessageMetadata md5sum ConstraintsMessage"),
        "JointConstraint": ("c02a15146bec0ce13564807805b008f0", f"{ROSSERIAL}, {NODEJS}, {EUS}, {LISP}"),
        # 0.11.x added CRASH, ABORT, START_STATE_INVALID, GOAL_STATE_INVALID, UNRECOGNIZED_GOAL_TYPE;
        # no generated code of that definition was found published.
        "MoveItErrorCodes": ("d6cfe51b76ea17850d7116c666a7d0f1",
                             "derived: moveit_msgs 0.11.4 msg/MoveItErrorCodes.msg"),
        "OrientationConstraint": ("183479d9281e5b4f23dc584f711d8a64", f"{ROSSERIAL} (with parameterization)"),
        "PositionConstraint": ("c83edf208d87d3aa3169f47775a58e6a", f"{ROSSERIAL}, {EUS}, C# RosMd5Sum"),
        "VisibilityConstraint": ("62cda903bfe31ff2e5fcdc3810d577ad", f"{ROSSERIAL}, {NODEJS}, {LISP}"),
        # the planned-path display (the commander's display_planned_path)
        "DisplayTrajectory": ("41936b74e168ba754279ae683ce3f121", f"{ROSJAVA} DisplayTrajectoryMessage"),
        "RobotTrajectory": ("dfa9556423d709a3729bcef664bddf67", f"{ROSSERIAL}, {NODEJS}, {EUS}, {LISP}"),
        "RobotState": ("968156f4aa4cb4018f1f2293eebcea8f", f"{ROSJAVA} RobotStateMessage"),
        "AttachedCollisionObject": ("30199ef516f64c8bc1edb1084ce4584e",
                                    f"{EUS}, {ROSJAVA} AttachedCollisionObjectMessage"),
        "CollisionObject": ("dbba710596087da521c07564160dfccb", f"{NODEJS}, {EUS} (with pose and subframes)"),
    },
    # object_recognition_msgs 0.4.2 (the Noetic release): the one type moveit_msgs/CollisionObject uses
    "object_recognition_msgs": {
        "ObjectType": ("ac757ec5be1998b0167e7efcda79e3cf", f"{ROSSERIAL}, {EUS}, {LISP}, C# RosMd5Sum"),
    },
}

REFERENCE = {f"{package}/{name}": entry for package, entries in _BY_PACKAGE.items()
             for name, entry in entries.items()}
DERIVED = frozenset(name for name, (_md5, found) in REFERENCE.items() if found.startswith("derived:"))


def _types_defined_by_files():
    """Every ROS type the .msg/.srv/.action files of our stand-in packages produce."""
    types = set()
    for package in PACKAGES:
        base = ROOT / "src" / package
        types |= {f"{package}/{f.stem}" for f in base.glob("msg/*.msg")}
        for f in base.glob("srv/*.srv"):
            types |= {f"{package}/{f.stem}{part}" for part in ("", "Request", "Response")}
        for f in base.glob("action/*.action"):
            types |= {f"{package}/{f.stem}{part}" for part in ACTION_PARTS}
    return types


def _generated_class(type_name):
    package, name = type_name.split("/")
    # A service's own class and its Request/Response live in <package>.srv; all else in .msg.
    for sub in ("srv", "msg"):
        try:
            module = importlib.import_module(f"{package}.{sub}")
        except ImportError:
            continue
        if hasattr(module, name):
            return getattr(module, name)
    raise AssertionError(f"no generated Python class for {type_name} (is the workspace built?)")


def test_reference_table_covers_every_definition_file():
    defined = _types_defined_by_files()
    assert defined, "no .msg/.srv/.action files found under src/"
    unchecked = sorted(defined - REFERENCE.keys())
    stale = sorted(REFERENCE.keys() - defined)
    assert not unchecked, f"types without a reference md5sum: {unchecked}"
    assert not stale, f"reference entries without a definition file: {stale}"


def test_derived_entries_are_the_documented_few():
    # Adding a type whose md5sum is merely computed, not found published, must be deliberate.
    assert DERIVED == {
        "ur_msgs/Analog", "ur_msgs/IOStates",
        "ur_dashboard_msgs/SetModeAction", "ur_dashboard_msgs/SetModeActionGoal",
        "ur_dashboard_msgs/SetModeActionFeedback", "ur_dashboard_msgs/SetModeGoal",
        "ur_dashboard_msgs/SetModeFeedback",
        "moveit_msgs/MoveItErrorCodes",
    }


@pytest.mark.parametrize("type_name", sorted(REFERENCE))
def test_md5sum_equals_upstream(type_name):
    expected, found = REFERENCE[type_name]
    cls = _generated_class(type_name)
    assert cls._type == type_name
    assert cls._md5sum == expected, (
        f"{type_name}: md5sum {cls._md5sum} != upstream {expected} ({found}); "
        f"the definition differs from ROS Noetic's field for field")
