# Message-only package, wire-compatible with ROS Noetic's object_recognition_msgs (see package.xml).
cmake_minimum_required(VERSION 3.16)
project(object_recognition_msgs)

find_package(catkin REQUIRED COMPONENTS message_generation)

add_message_files(DIRECTORY msg FILES ObjectType.msg)

generate_messages()

catkin_package(CATKIN_DEPENDS message_runtime)
