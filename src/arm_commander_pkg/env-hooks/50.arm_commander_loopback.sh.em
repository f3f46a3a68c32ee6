# generated from arm_commander_pkg/env-hooks/50.arm_commander_loopback.sh.em
#
# Loopback by default (README: "Network exposure"). Sourced by devel/setup.bash (and the
# install space's setup.bash) after the system's hooks:
# - ROS_IP=127.0.0.1 unless ROS_IP or ROS_HOSTNAME is set: rospy, rosmaster and roslaunch then
#   bind their XML-RPC and TCPROS servers to 127.0.0.1 (rosgraph.network.get_bind_address),
#   roscpp its TCPROS server. Set ROS_IP to this machine's address to open the graph up.
# - ROS_ETC_DIR=this package's etc/ros, whose roscore.xml starts our Python rosout node
#   (loopback like every rospy node) instead of Debian's C++ one, whose XML-RPC server
#   (xmlrpcpp) binds 0.0.0.0 whatever ROS_IP says. The system hook 1.ros_etc_dir.sh sets
#   //etc/ros on every source, so only that default is replaced; a ROS_ETC_DIR pointing
#   anywhere else is kept. `export ROS_ETC_DIR=/etc/ros` afterwards restores Debian's roscore.

if [ -z "${ROS_IP:-}" ] && [ -z "${ROS_HOSTNAME:-}" ]; then
  export ROS_IP=127.0.0.1
fi

case "${ROS_ETC_DIR:-}" in
  ""|/etc/ros|/etc/ros/|//etc/ros|//etc/ros/)
@[if DEVELSPACE]@
    export ROS_ETC_DIR="@(CMAKE_CURRENT_SOURCE_DIR)/etc/ros"
@[else]@
    export ROS_ETC_DIR="@(CMAKE_INSTALL_PREFIX)/@(CATKIN_PACKAGE_SHARE_DESTINATION)/etc/ros"
@[end if]@
    ;;
esac
