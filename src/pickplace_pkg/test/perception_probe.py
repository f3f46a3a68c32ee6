"""Test client of the perception node (run by test_perception_node_ros.py in its own process):
renders belt frames (perception_scene.py) with a box moving at 0.1 m/s, publishes each as
sensor_msgs/Image + CameraInfo with the camera's pose on /tf_static, waits for the node's
DetectedObjects of that stamp, and prints one JSON line: per frame the objects, the truth and
the latency; the TF frame of the object at the last stamp."""
from __future__ import annotations

import json
import math
import sys
import threading
import time

import rospy
import tf2_ros
from pickplace_pkg.msg import DetectedObjects
from sensor_msgs.msg import CameraInfo, Image

from arm_commander.geometry import transforms as tf
from arm_commander.ros.convert import matrix_from_pose, matrix_from_transform, transform_stamped
from perception_scene import BeltScene

CAMERA_FRAME = "overhead_camera_optical_frame"
FRAMES = 10
DT = 0.1
SPEED = 0.1


def main() -> int:
    rospy.init_node("perception_probe")
    scene = BeltScene()
    scene.add("box", "box", (0.10, 0.06, 0.05), "red", -0.25, 0.05, 0.5)
    static = tf2_ros.StaticTransformBroadcaster()
    static.sendTransform(transform_stamped(scene.camera_pose(), "world", CAMERA_FRAME, rospy.Time.now()))
    buffer = tf2_ros.Buffer(cache_time=rospy.Duration(60.0))
    tf2_ros.TransformListener(buffer)
    got = {}
    cond = threading.Condition()

    def on_objects(msg):
        with cond:
            got[msg.header.stamp.to_nsec()] = (msg, time.monotonic())
            cond.notify_all()
    rospy.Subscriber("objects", DetectedObjects, on_objects, queue_size=20)
    image_pub = rospy.Publisher("overhead_camera/image_raw", Image, queue_size=1)
    info_pub = rospy.Publisher("overhead_camera/camera_info", CameraInfo, queue_size=1)
    deadline = time.monotonic() + 60.0
    while image_pub.get_num_connections() == 0 or info_pub.get_num_connections() == 0:
        if time.monotonic() > deadline:
            print("RESULT " + json.dumps({"error": "the node did not subscribe within 60 s"}), flush=True)
            return 1
        time.sleep(0.05)
    start = rospy.Time.now()
    frames = []
    for k in range(FRAMES):
        t = k * DT
        scene.place("box", -0.25 + SPEED * t, 0.05, 0.5)
        rgb, K, T = scene.render()
        stamp = start + rospy.Duration.from_sec(t)
        info = CameraInfo(width=rgb.shape[1], height=rgb.shape[0], K=K.ravel().tolist(), distortion_model="plumb_bob")
        info.header.stamp, info.header.frame_id = stamp, CAMERA_FRAME
        image = Image(height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8", step=3 * rgb.shape[1],
                      data=rgb.tobytes())
        image.header.stamp, image.header.frame_id = stamp, CAMERA_FRAME
        key = stamp.to_nsec()
        # Up to three sends of the frame: on a loaded machine the camera_info may reach the node
        # after the image, which the node then cannot use (no K yet) and rightly skips.
        for _ in range(3):
            with cond:
                info_pub.publish(info)
                time.sleep(0.05)      # camera_info first (the node needs K before the image)
                sent = time.monotonic()
                image_pub.publish(image)
                cond.wait_for(lambda key=key: key in got, timeout=10.0)
                entry = got.get(key)
            if entry is not None:
                break
        if entry is None:
            frames.append({"t": t, "objects": None})
            continue
        msg, received = entry
        truth = scene.objects["box"].top_centre().tolist()
        objects = []
        for o in msg.objects:
            T_o = matrix_from_pose(o.pose)
            objects.append({"id": o.id, "child": o.child_frame_id, "frame": msg.header.frame_id,
                            "position": T_o[:3, 3].tolist(), "yaw": math.atan2(T_o[1, 0], T_o[0, 0]),
                            "velocity": [o.linear_velocity.x, o.linear_velocity.y, o.linear_velocity.z],
                            "size": [o.size.x, o.size.y, o.size.z], "shape": o.shape, "colour": o.colour,
                            "observations": o.observations})
        frames.append({"t": t, "objects": objects, "truth": truth, "truth_yaw": 0.5, "latency": received - sent})
    result = {"frames": frames}
    last = next((f for f in reversed(frames) if f["objects"]), None)
    if last:
        child = last["objects"][0]["child"]
        try:
            tf_msg = buffer.lookup_transform("world", child, start + rospy.Duration.from_sec(last["t"]),
                                             rospy.Duration(5.0))
            T_tf = matrix_from_transform(tf_msg.transform)
            result["tf"] = {"child": child, "position": T_tf[:3, 3].tolist(),
                            "yaw": float(tf.matrix_to_rpy(T_tf[:3, :3])[2])}
        except tf2_ros.TransformException as exc:
            result["tf_error"] = str(exc)
    scene.close()
    print("RESULT " + json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
