// ddmr/tools/check_cli.hpp — `ddmr check`: the preflight a robot builder runs first
// (docs/safety.md, "Preflight: ddmr check").
//
// Listen only (nothing is sent): the node ids heard, heartbeat rates, drive states and errors,
// the bus's error state and error frames, the measured bus load against the budget, each
// against the configuration. With --enable, then, for each wheel in turn (the other held
// disabled and confirmed so; both together only where one shared controlword drives both, which
// the output says): a zero-torque enable through the protocol's own driver (enable mask), the
// wheel-direction check (the wheel's angle printed live while the user turns it forward by hand;
// forward must count positive), and the host-loss test (the host goes silent; the drive must
// react within the configured time: ODrive watchdog, CANopen heartbeat consumer). Everything a protocol contributes comes from its
// descriptor's PreflightProtocol (ddmr/drivers/preflight.hpp). The options are parsed by the
// command line (tools/cli.hpp); run_check() lives in the executable (tools/src/check_main.cpp).
#pragma once

#include <optional>
#include <string>

namespace ddmr::tools {

struct CheckOptions {
    std::string config_file;
    std::optional<std::string> interface;  // overrides can.interface
    double listen_s = 2.0;                 // [s] the listen-only phase
    bool enable = false;                   // then enable, direction and host-loss tests
    double rate_hz = 0.0;                  // [Hz] zero-torque loop while enabled; 0 = loop.rate_hz
    double hold_s = 0.5;                   // [s] zero torque held before the direction check
    double turn_s = 10.0;                  // [s] the direction check: angles printed this long; 0 = skip
    double turn_min_rad = 0.5;             // [rad] a wheel must turn at least this far forward
};

// Exit code: 0 everything matched the configuration, 1 a mismatch (the reasons printed),
// 2 bad input (configuration, a protocol without preflight), nothing sent.
int run_check(const CheckOptions& opt);

}  // namespace ddmr::tools
