// The shipped files relative to the executable, and the configuration search order
// (host/paths.hpp; docs/deploy.md, "Where ddmr looks for its files").
#include "ddmr/host/paths.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "ddmr/settings/yaml_reader.hpp"

#ifndef DDMR_BIN_TO_SHARE
#error "DDMR_BIN_TO_SHARE (bin -> share/ddmr, relative) comes from host/CMakeLists.txt"
#endif

namespace ddmr::host {

using namespace ddmr::settings;

namespace fs = std::filesystem;

std::string executable_dir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : exe.parent_path().string();
}

std::string share_dir() {
    const std::string exe = executable_dir();
    if (exe.empty()) return DDMR_BIN_TO_SHARE;  // relative to the working directory: the best left
    return (fs::path(exe) / DDMR_BIN_TO_SHARE).lexically_normal().string();
}

std::string shipped_config_dir() { return (fs::path(share_dir()) / "config").string(); }

std::string sysconf_dir() {
    const char* env = std::getenv("DDMR_SYSCONF_DIR");
    return env && *env ? std::string(env) : std::string("/etc/ddmr");
}

ConfigSearch default_config_search() { return {sysconf_dir(), shipped_config_dir()}; }

namespace {
// Present at all: a file, a folder, or a link (even a dangling one).
bool present(const fs::path& p) {
    std::error_code ec;
    const fs::file_status s = fs::symlink_status(p, ec);
    return !ec && fs::exists(s);
}
// Refuses what is there but cannot serve as a configuration, naming the path.
void check_readable(const fs::path& p) {
    std::error_code ec;
    const fs::file_status s = fs::status(p, ec);
    if (ec || !fs::exists(s)) throw ConfigError(p.string() + ": a link to nothing (" + ec.message() + ")");
    if (!fs::is_regular_file(s))
        throw ConfigError(p.string() + ": not a regular file (a configuration must be a YAML file)");
    const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw ConfigError(p.string() + ": cannot read the configuration file: " + std::strerror(errno));
    ::close(fd);
}
}  // namespace

std::string resolve_config_file(const std::string& name, const std::string& including_dir, const ConfigSearch& search) {
    if (name.empty()) throw ConfigError("a configuration file name must not be empty");
    const fs::path n(name);
    if (n.is_absolute()) {
        if (!present(n)) throw ConfigError(name + ": cannot open the configuration file: no such file");
        check_readable(n);
        return name;
    }
    std::vector<fs::path> tried;
    tried.push_back(including_dir.empty() ? n : fs::path(including_dir) / n);
    if (!search.sysconf.empty()) tried.push_back(fs::path(search.sysconf) / n);
    if (!search.shipped.empty()) tried.push_back(fs::path(search.shipped) / n);
    for (const fs::path& p : tried) {
        if (!present(p)) continue;
        check_readable(p);
        return p.string();
    }
    std::string msg = name + ": cannot open the configuration file: no such file (looked for ";
    for (std::size_t i = 0; i < tried.size(); ++i) msg += (i ? ", " : "") + tried[i].string();
    throw ConfigError(msg + ")");
}

void check_output_dir(const std::string& dir) {
    // Nothing is created here (a later refusal must leave nothing behind): the folder if it
    // exists, else the nearest existing folder above it, must take a new file (one is created
    // and removed at once). The run creates the missing folders.
    std::error_code ec;
    const fs::path target = fs::absolute(dir, ec).lexically_normal();
    if (ec) throw ConfigError("output.dir = '" + dir + "': " + ec.message());
    fs::path p = target;
    while (!present(p) && p.has_relative_path()) p = p.parent_path();
    const bool exists = p == target;
    if (!fs::is_directory(p, ec))
        throw ConfigError(
            "output.dir = '" + dir + "': " +
            (exists ? std::string("not a folder") : "cannot create the folder: " + p.string() + " is not a folder"));
    const std::string probe = (p / (".ddmr-write-check-" + std::to_string(::getpid()))).string();
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0)
        throw ConfigError("output.dir = '" + dir + "': " +
                          (exists ? std::string("cannot write in the folder: ")
                                  : "cannot create the folder (in " + p.string() + "): ") +
                          std::strerror(errno));
    ::close(fd);
    ::unlink(probe.c_str());
}

}  // namespace ddmr::host
