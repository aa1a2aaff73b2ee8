# SPDX-License-Identifier: GPL-3.0-or-later
# engine/robot: UR10 kinematics, the Robot interface (what a UR controller offers) and the safety
# check of every commanded move.
waymark_add_module(NAME robot
  SOURCES kinematics.cc move_check.cc gripper.cc
  PUBLIC_DEPS waymark::geometry)
waymark_add_gtest(NAME robot_test
  SOURCES kinematics_test.cc move_check_test.cc
  DEPS waymark::robot)
