// ddmr/tools/dds_cli.hpp — `ddmr teleop`, `ddmr send-path`, `ddmr echo`: ROS 2 topics from the
// terminal, for users without ROS (docs/ros2.md "Tools"). The command line: tools/src/cli.cpp;
// the commands: tools/src/dds_tools.cpp (a build without Cyclone DDS: a stub that says so,
// exit 2). Each takes the dds.* settings of a --config file, then the command line's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace ddmr::tools {

struct DdsToolOptions {
    std::string config_file;                 // "" = the dds.* defaults
    std::optional<std::uint32_t> domain_id;  // --domain
    std::optional<std::string> ns;           // --namespace
    std::optional<std::string> interface;    // --interface
    std::optional<std::string> peers;        // --peers
    std::optional<std::string> keystore;     // --keystore (dds.security.keystore)
    std::optional<std::string> enclave;      // --enclave (dds.security.enclave)
    bool allow_insecure_network = false;     // --allow-insecure-network (dds.allow_insecure_network)
    double wait_s = 5.0;                     // --wait: discovery of the other side [s]
};

struct TeleopOptions {
    DdsToolOptions dds;
    double v_m_s = 0.0;                // --v
    double omega_rad_s = 0.0;          // --omega
    std::optional<double> duration_s;  // --duration (default 1 s; --keyboard: until q or end of input)
    double rate_hz = 10.0;             // --rate
    bool keyboard = false;             // --keyboard
    double v_step_m_s = 0.05;          // keyboard steps
    double omega_step_rad_s = 0.1;
    std::optional<std::string> command;  // --command arm|stop|estop|reset: send it once (no velocities)
};

struct SendPathOptions {
    DdsToolOptions dds;
    std::string file;                 // FILE.csv: x,y [m] (with --times: x,y,t [s])
    std::optional<double> speed_m_s;  // --speed: stamps from the distance along the path
    bool times = false;               // --times: stamps from the third column
    double start_delay_s = 0.5;       // --start-delay: the first pose's stamp is now + this
};

struct EchoOptions {
    DdsToolOptions dds;
    std::string topic;                // cmd_vel | path | command | odom | tf | joint_states | diagnostics | record
    std::optional<long long> count;   // --count: exit 0 after N messages
    std::optional<double> timeout_s;  // --timeout: exit 1 if fewer than --count (or none) arrived by then
};

// The topic names `ddmr echo` knows.
inline constexpr const char* kEchoTopics[] = {"cmd_vel", "path",         "command",     "odom",
                                              "tf",      "joint_states", "diagnostics", "record"};

int run_teleop(const TeleopOptions& o);
int run_send_path(const SendPathOptions& o);
int run_echo(const EchoOptions& o);

}  // namespace ddmr::tools
