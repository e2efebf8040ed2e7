# SPDX-License-Identifier: BSD-3-Clause
# hal/: the bus seam. include/ holds only interfaces (frame, bus, CRC); can/ the protocol codec and the
# DBC that describes it; backends are siblings: socketcan/ (Linux), slcan/ (a serial line), inprocess/ (tests).
add_library(svfc_hal_api INTERFACE)
target_include_directories(svfc_hal_api INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(svfc_hal_api INTERFACE svfc::common)
add_library(svfc::hal_api ALIAS svfc_hal_api)

add_library(svfc_can_protocol STATIC can/src/protocol.cpp)
target_include_directories(svfc_can_protocol PUBLIC can/include)
target_link_libraries(svfc_can_protocol PUBLIC svfc::hal_api PRIVATE svfc_embedded_flags)
svfc_warnings(svfc_can_protocol)
add_library(svfc::can_protocol ALIAS svfc_can_protocol)

add_library(svfc_hal_inprocess STATIC inprocess/src/inprocess_bus.cpp)
target_include_directories(svfc_hal_inprocess PUBLIC inprocess/include)
target_link_libraries(svfc_hal_inprocess PUBLIC svfc::hal_api PRIVATE svfc_embedded_flags)
svfc_warnings(svfc_hal_inprocess)

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(svfc_hal_socketcan STATIC socketcan/src/socketcan_bus.cpp)
  target_include_directories(svfc_hal_socketcan PUBLIC socketcan/include)
  target_link_libraries(svfc_hal_socketcan PUBLIC svfc::hal_api PRIVATE svfc_embedded_flags)
  svfc_warnings(svfc_hal_socketcan)
endif()

# SecOC-style authentication (AES-128-CMAC, freshness): its own folder and libraries (svfc::secoc,
# svfc::secoc_keyfile on Linux); see hal/secoc/README.md.
add_subdirectory(secoc)

# The authenticated frame path of the protocol (can/secured.hpp): which frames carry a MAC, the sample
# authenticator, the freshness sync over the bus and the SecuredBus decorator.
add_library(svfc_can_secured STATIC can/src/secured.cpp)
target_link_libraries(svfc_can_secured PUBLIC svfc::can_protocol svfc::secoc PRIVATE svfc_embedded_flags)
svfc_warnings(svfc_can_secured)
add_library(svfc::can_secured ALIAS svfc_can_secured)
set(SVFC_SECOC_HAVE_MBEDTLS ${SVFC_SECOC_HAVE_MBEDTLS} PARENT_SCOPE)

# SLCAN: a CAN bus over a serial line (the board's UART to Linux's slcan driver); no OS, builds everywhere.
add_library(svfc_hal_slcan STATIC slcan/src/slcan.cpp)
target_include_directories(svfc_hal_slcan PUBLIC slcan/include)
target_link_libraries(svfc_hal_slcan PUBLIC svfc::hal_api PRIVATE svfc_embedded_flags)
svfc_warnings(svfc_hal_slcan)
add_library(svfc::hal_slcan ALIAS svfc_hal_slcan)
