// ddmr/host/paths.hpp — where `ddmr` finds the files it ships, and the configuration search order
// (docs/deploy.md, "Where ddmr looks for its files").
//
// No path is compiled in: the shipped files are found relative to the executable, so an installed
// tree works wherever it is unpacked (/usr, a DESTDIR, a `dpkg-deb -x` root) and never reaches
// into the source or build tree of the machine that built it.
//   <prefix>/bin/ddmr  ->  <prefix>/share/ddmr/          plot_compare.py
//                          <prefix>/share/ddmr/config/   paper.yaml, the CAN configurations
// The build tree has the same layout: build/tools/ddmr -> build/share/ddmr/, a copy of config/
// made by the build (host/CMakeLists.txt).
//
// A configuration named by a relative path (`--config NAME`, `base: NAME`) is looked for
//   1. relative to the including file's folder (for --config: the working directory),
//   2. in the system configuration folder, /etc/ddmr (the environment variable DDMR_SYSCONF_DIR
//      replaces it: tests, staging; the service does not set it),
//   3. in the shipped configurations, <prefix>/share/ddmr/config.
// An absolute path is taken as it is. Start-up code only (allocates, throws).
#pragma once

#include <string>
#include <vector>

namespace ddmr::host {

// The folder of the running executable (/proc/self/exe); empty if it cannot be read.
std::string executable_dir();
// <executable_dir>/<DDMR_BIN_TO_SHARE> (host/CMakeLists.txt: the install's bin -> share/ddmr, e.g.
// "../share/ddmr"), normalised.
std::string share_dir();
// share_dir() + "/config".
std::string shipped_config_dir();
// $DDMR_SYSCONF_DIR if set and not empty, else /etc/ddmr.
std::string sysconf_dir();

// The folders a relative configuration name is looked up in, in order (see above).
struct ConfigSearch {
    std::string sysconf;  // sysconf_dir()
    std::string shipped;  // shipped_config_dir()
};
ConfigSearch default_config_search();

// The file `name` (from a file in `including_dir`, or the working directory when empty) stands
// for: the first of the search folders that holds it. Throws ConfigError naming every path tried
// when none does, and naming the path when the first one found is not a readable regular file
// (a directory, a dangling link, no read permission): an unreadable /etc/ddmr file is an error,
// never silently passed over for the shipped one.
std::string resolve_config_file(const std::string& name, const std::string& including_dir, const ConfigSearch& search);
inline std::string resolve_config_file(const std::string& name, const std::string& including_dir) {
    return resolve_config_file(name, including_dir, default_config_search());
}

// Proves the output folder `dir` (output.dir, --out) writable, or creatable where it does not
// exist yet (a file created and removed in it or in the nearest folder above), before anything
// is opened: a run whose telemetry could not be written is refused at start, not found out
// after the drives were enabled. Creates nothing. Throws ConfigError naming the folder and the
// reason.
void check_output_dir(const std::string& dir);

// "ddmr <version> (git <revision>)", from the build (host/CMakeLists.txt, cmake/git_revision.cmake).
std::string version_string();

}  // namespace ddmr::host
