// ddmr/host/board_header.hpp — a parsed configuration as a C++ header of constexpr values, for a
// board image that cannot parse YAML (boards/mps2-an500/: `ddmr config --emit-header FILE`).
#pragma once

#include <string>

#include "ddmr/host/app_config.hpp"

namespace ddmr::host {

// The header's text: the firmware's and the simulated robot's config structs with every field,
// exactly (doubles round-trip: %.17g), after the same resolution `ddmr run` makes (the initial
// pose, the reference plan's checks). Throws ConfigError for what a board run does not build: a
// backend other than sim, a waypoint file, a time-scaled reference (start from rest, relative to
// the start, decelerating stop).
std::string format_board_header(const AppConfig& cfg);

// `ddmr config --emit-header out --config file`: loads `file` as `ddmr run` does, writes the header
// to `out` (whole or not at all: a temporary file renamed). 0 done, 2 bad input (message on stderr).
int emit_board_header(const std::string& config_file, const std::string& out);

}  // namespace ddmr::host
