// make_dds_producer in a build without Cyclone DDS (host/CMakeLists.txt): never reached
// through the configuration (dds.enabled is refused there), so it only says why.
#include <stdexcept>

#include "ddmr/host/dds_producer.hpp"

namespace ddmr::host {

std::unique_ptr<LiveProducer> make_dds_producer(const AppConfig&) {
    throw std::runtime_error(
        "this ddmr was built without the DDS interface (CMake option DDMR_DDS off, or Cyclone DDS not found)");
}
}  // namespace ddmr::host
