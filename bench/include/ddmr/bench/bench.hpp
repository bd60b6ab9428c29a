// ddmr/bench/bench.hpp — `ddmr bench`: the timing benchmarks (docs/benchmarks.md).
//
//   micro   the cycle's stages in ns per call (Google Benchmark, bench/micro_bench.cpp; runs
//           that binary with the flags given)
//   jitter  the real loop's wake-up latency side by side with cyclictest's, alternating, same
//           period / priority / cycles; plus the loop's compute and I/O times
//   can     over a CAN interface with the simulated drives (ddmr sim-node): time from sending a
//           cycle's torque frames to having both wheels' new feedback
//
// The options are parsed by the command line (tools/cli.hpp), checked there; run_bench() lives
// in the executable (bench/src/bench.cpp). Benchmarks measure; they never judge.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace ddmr::bench {

// Bad command-line input found after parsing (a duration too short for its slices):
// exit code 2, the message names the option.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct BenchJitterOptions {
    std::vector<double> rates{1000.0, 2000.0, 5000.0};  // [Hz], each period a whole number of us
    double seconds = 30.0;                              // [s] per rate and per tool
    int slices = 0;                                     // 0: about 3 s each, at most 10
    int priority = 80;                                  // SCHED_FIFO of both; 0 = SCHED_OTHER
    int cpu = -1;                                       // -1: not pinned
    std::string config;                                 // the loop's configuration
    std::string cyclictest = "/usr/bin/cyclictest";
    std::string out = "out/bench";
    // --dds-traffic (a build with the DDS interface only): per slice the loop runs twice more,
    // both as live runs of the same configuration (default config/live-dds.yaml): without the DDS
    // interface, and with dds.enabled while a peer in this process (its own Cyclone participant,
    // loopback, domain dds_domain) publishes cmd_vel at dds_cmd_hz, far-away paths of 256 poses at
    // dds_path_hz and reads odom, tf, joint_states, diagnostics and the record; the velocity steps
    // in its cmd_vel give the command-to-torque latency (docs/benchmarks.md).
    bool dds_traffic = false;
    double dds_cmd_hz = 1000.0;  // [Hz] cmd_vel
    double dds_path_hz = 2.0;    // [Hz] paths (0 = none)
    int dds_domain = 230;        // DDS domain id of the benchmark (loopback)
};

struct BenchCanOptions {
    std::string config;         // required: a configuration with backend: can
    double seconds = 10.0;      // [s] measured cycles = seconds x loop rate
    double rate_hz = 0.0;       // [Hz] 0 = loop.rate_hz of the configuration
    int priority = 70;          // the measuring thread (as the firmware in docs/hil.md)
    int node_priority = 80;     // the sim-node: drives have their own CPUs, a busy host must not starve them
    double node_rate_hz = 0.0;  // [Hz] the sim-node's tick rate (0: its default, 2 x the loop rate)
    bool sim_node = true;
    std::string out = "out/bench";
};

// `ddmr bench dds-peer` (hidden): the DDS peer process of `bench jitter --dds-traffic`, started by
// it (bench/src/dds_bench_peer.cpp). Prints "ready" once its entities exist, "armed" once it
// has matched the node and sent arm; on SIGTERM (or after `seconds`) the velocity steps it wrote
// ("step <CLOCK_MONOTONIC ns> <v>") and its counts, then exits.
struct BenchDdsPeerOptions {
    int domain = 230;
    double cmd_hz = 1000.0;     // [Hz] cmd_vel
    double path_hz = 2.0;       // [Hz] paths of 256 poses, 100 m away (refused by the join check)
    double step_v_m_s = 0.002;  // [m/s] cmd_vel's v alternates between 0 and this
    double hold_s = 0.12;       // [s] each value held this long, plus up to hold_jitter_s (uniform)
    double hold_jitter_s = 0.02;
    double seconds = 600.0;  // [s] the longest it runs
};

enum class Benchmark { micro, jitter, can, dds_peer };

struct BenchOptions {
    Benchmark which = Benchmark::micro;
    std::vector<std::string> micro_args;  // passed to Google Benchmark as given
    BenchJitterOptions jitter;
    BenchCanOptions can;
    BenchDdsPeerOptions dds_peer;
};

// The peer's main (a build without the DDS interface: says so, returns 1).
int run_dds_bench_peer(const BenchDdsPeerOptions& o);

// Runs the benchmark; returns the exit code: 0 it ran, 1 it could not (cyclictest missing or
// failing, a backend that would not start), 2 bad input found late (a configuration).
int run_bench(const BenchOptions& opt);

}  // namespace ddmr::bench
