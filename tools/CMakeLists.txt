# SPDX-License-Identifier: BSD-3-Clause
# Host tools written in C++.
add_executable(svfc_selftest_reference selftest_reference.cpp)
target_link_libraries(svfc_selftest_reference PRIVATE svfc::selftest)
svfc_warnings(svfc_selftest_reference)


# Foreign frames (random, on-ID, CRC-valid, replayed) against ControlNode and the actuator nodes
# (docs/reliability.md).
add_executable(svfc_frame_campaign frame_campaign.cpp)
target_link_libraries(svfc_frame_campaign PRIVATE svfc::app svfc_hal_inprocess svsim_nodes svfc::can_secured)
svfc_warnings(svfc_frame_campaign)
