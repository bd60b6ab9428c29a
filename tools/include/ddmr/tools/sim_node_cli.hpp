// ddmr/tools/sim_node_cli.hpp — `ddmr sim-node`: the simulated robot behind emulated CAN drives.
//
// The options are parsed and checked by the command line (tools/cli.hpp); run_sim_node() lives
// in the executable (tools/src/sim_node_main.cpp).
#pragma once

#include <optional>
#include <string>

#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/sim/sim_node.hpp"

namespace ddmr::tools {

struct SimNodeOptions {
    std::string config_file;
    std::optional<std::string> protocol;   // overrides can.protocol (a name of the protocol table)
    std::optional<std::string> interface;  // overrides can.interface
    double rate_hz = 0.0;                  // [Hz] 0: 2 × loop.rate_hz
    double duration_s = 0.0;               // [s] 0: until SIGINT/SIGTERM
    std::string out_dir = "out";
    int log_every = 1;       // true-state CSV: one row every N steps
    double die_at_s = -1.0;  // [s] "go silent": the process kills itself (SIGKILL)
    sim::FaultSwitches faults{};
};

// Runs the node; returns the process exit code (2 for bad input, 1 for a bus failure).
int run_sim_node(const SimNodeOptions& opt);

}  // namespace ddmr::tools
