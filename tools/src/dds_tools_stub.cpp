// `ddmr teleop / send-path / echo` in a build without Cyclone DDS (CMake option DDMR_DDS off, or
// Cyclone DDS not found): each says so and exits 2 (tools/CMakeLists.txt).
#include <cstdio>

#include "ddmr/tools/dds_cli.hpp"

namespace ddmr::tools {

namespace {
int no_dds(const char* cmd) {
    std::fprintf(
        stderr,
        "ddmr %s: this ddmr was built without the DDS interface (CMake option DDMR_DDS off, or Cyclone DDS not "
        "found: Debian cyclonedds-dev cyclonedds-tools)\n",
        cmd);
    return 2;
}
}  // namespace
int run_teleop(const TeleopOptions&) { return no_dds("teleop"); }
int run_send_path(const SendPathOptions&) { return no_dds("send-path"); }
int run_echo(const EchoOptions&) { return no_dds("echo"); }
}  // namespace ddmr::tools
