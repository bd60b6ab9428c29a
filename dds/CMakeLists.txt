# The DDS interface on Eclipse Cyclone DDS (docs/ros2.md): Linux application only, never firmware/.
#   ddmr_dds_api   the Cyclone-free headers (settings, the seam): every build
#   ddmr_dds       the node, the IDL types (idlc), the participant plumbing: DDMR_DDS and Cyclone found
# Its users sit above it: the live producer of `ddmr run` (host/), the DDS verbs (tools/), the
# benchmark's peer (bench/), each with a stub that says the build has no DDS.
option(DDMR_DDS "Build the DDS interface (ROS 2 topics over Cyclone DDS; docs/ros2.md)" ON)

add_library(ddmr_dds_api INTERFACE)
target_include_directories(ddmr_dds_api INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# DDS Security's files: validation (the configuration parser) and `ddmr keys`, on libcrypto
# (Debian libssl-dev; docs/ros2.md "Security"). Every build: no Cyclone DDS header.
find_package(OpenSSL 3.0 REQUIRED)
add_library(ddmr_dds_security STATIC src/security.cpp)
target_link_libraries(ddmr_dds_security PUBLIC ddmr_dds_api PRIVATE OpenSSL::Crypto)

set(DDMR_HAVE_DDS OFF)
if(DDMR_DDS)
  find_package(CycloneDDS QUIET CONFIG)
  if(CycloneDDS_FOUND)
    set(DDMR_HAVE_DDS ON)
  else()
    message(WARNING "DDMR_DDS: Cyclone DDS not found (Debian cyclonedds-dev, cyclonedds-tools): building without the DDS interface")
  endif()
endif()
set(DDMR_HAVE_DDS ${DDMR_HAVE_DDS} PARENT_SCOPE)
set(DDMR_HAVE_DDS ${DDMR_HAVE_DDS} CACHE INTERNAL "the DDS interface is built")

# The IDL files, written after the ROS 2 message definitions (one per package).
set(DDMR_DDS_IDL
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/builtin_interfaces.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/std_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/geometry_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/nav_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/tf2_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/sensor_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/diagnostic_msgs.idl)
set(DDMR_DDS_IDL ${DDMR_DDS_IDL} CACHE INTERNAL "the IDL files of the DDS interface")
set(DDMR_DDS_IDL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/idl CACHE INTERNAL "")

if(DDMR_HAVE_DDS)
  # ROS 2's types are final (rmw_cyclonedds, rosidl): plain CDR (XCDR1) on the wire.
  # (Cyclone 0.10's BASE_DIR fails for files at the base itself: INCLUDES instead.)
  idlc_generate(TARGET ddmr_dds_idl FILES ${DDMR_DDS_IDL} INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/idl
                DEFAULT_EXTENSIBILITY final)
  # The generated C is compiled once, into ddmr_dds (the idlc target's sources are INTERFACE:
  # linked PRIVATE, so that its consumers get the headers only).
  add_library(ddmr_dds STATIC src/node.cpp src/participant.cpp src/audit.cpp)
  target_link_libraries(ddmr_dds PRIVATE ddmr_dds_idl PUBLIC ddmr_dds_api ddmr_dds_security CycloneDDS::ddsc Threads::Threads)
  target_include_directories(ddmr_dds PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
  add_dependencies(ddmr_dds ddmr_dds_idl_generate)
endif()
