// ddmr/tools/cli.hpp — the `ddmr` command line: parsed strictly, every value checked.
//
// Every option also lives in the YAML file; the command line overrides it.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddmr/tools/app_config.hpp"
#include "ddmr/tools/runner.hpp"

namespace ddmr::tools {

class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A command-line number: the whole of `v`, finite, in [lo, hi]; else UsageError naming `opt`,
// e.g. "--rate 'x': not a number", "--rate 0: must be in [1.000000, 10000.000000]". Every verb's
// parser uses it.
double number_arg(const std::string& opt, const std::string& v, double lo, double hi);

struct CliCommand {
    std::string verb = "run";
    bool help = false;
    std::string config_file;
    std::optional<std::string> controller, kinematic, trajectory, out_dir;
    std::optional<double> duration_s;
    std::optional<long long> seed;
    bool realtime = false;
};

// `default_config` is used when --config is not given.
CliCommand parse_cli(const std::vector<std::string>& args, const std::string& default_config);
std::string usage_text();
// Throws ConfigError/UsageError naming the option for a value the config cannot take.
void apply_overrides(const CliCommand& cmd, AppConfig& cfg);
// Validates the backend's own configuration section (CAN: every key, and the bus budget at the
// loop rate) before anything is opened. Throws ConfigError.
void validate_backend_config(const AppConfig& cfg);
// Registers the backends this executable has (CAN drivers) in `hooks`.
void install_backends(RunHooks& hooks);

}  // namespace ddmr::tools
