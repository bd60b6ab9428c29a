// ddmr/host/io.hpp — start-up file input and the telemetry writer thread (Linux side).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "ddmr/firmware/live_mailbox.hpp"
#include "ddmr/firmware/telemetry.hpp"
#include "ddmr/firmware/timing.hpp"
#include "ddmr/firmware/trajectory.hpp"

namespace ddmr::host {

// Bad input data (a CSV file): the message names the file and the row. Exit code 2.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Waypoints from CSV text: one "x,y" row per point [m]; an optional header row "x,y"; '#'
// comments and blank lines are skipped. Errors (InputError) name `name` and the row:
// a malformed row, a non-finite number, fewer than 2 points, more than fw::kMaxWaypoints.
// The CSV readers' cells: s without leading and trailing blanks (space, tab, CR), and s (trimmed,
// a leading '+' allowed) as a whole decimal number, nothing after it.
std::string trim(const std::string& s);
bool parse_double(const std::string& s, double& out);

std::vector<Eigen::Vector2d> parse_waypoints_csv(const std::string& text, const std::string& name);
std::vector<Eigen::Vector2d> load_waypoints_csv(const std::string& path);

// The CSV header line (with units) for fw::Record.
std::string telemetry_csv_header();
// One record as a CSV line (shortest round-trip decimal: deterministic). Returns chars written.
std::size_t format_telemetry_row(const fw::Record& r, char* buf, std::size_t cap);

// The cycle's wake-up lateness and compute time over the records the writer has seen [µs].
struct CycleStats {
    std::uint64_t records = 0;
    double lateness_p50_us = 0.0, lateness_p99_us = 0.0, lateness_max_us = 0.0;
    double compute_p50_us = 0.0, compute_p99_us = 0.0, compute_max_us = 0.0;
};

// The records handed on by the writer thread (the one thread that pops the telemetry ring) to a
// live producer (the DDS node's publisher, host/dds_producer.hpp), never by the cycle: after
// each drain the newest record (`latest`), every `decimation`-th cycle's record (`decimated`,
// by Record::cycle; 0 = none; a full ring drops and counts) and the timing figures (`stats`).
// All lock-free, single producer (the writer), single consumer.
struct RecordTap {
    static constexpr std::size_t kDecimatedCapacity = 1024;
    std::uint32_t decimation = 0;       // set before the writer starts
    std::int64_t poll_ns = 20'000'000;  // [ns] the writer's wake-up period (at most 20 ms)
    fw::LatestValue<fw::Record> latest;
    fw::SpscRing<fw::Record, kDecimatedCapacity> decimated;
    fw::LatestValue<CycleStats> stats;
    std::atomic<std::uint64_t> decimated_dropped{0};
    // The cycle thread's heap allocations since its loop began, counted by the allocation counter
    // (RunHooks::mirror_allocations) as they happen: 0 on a healthy run. Not by the writer.
    std::atomic<std::uint64_t> cycle_allocations{0};
    std::atomic<bool> allocations_counted{false};  // the counter is built in and mirrors into it
};

// Drains a TelemetryRing to a CSV file on its own thread. start() opens the file (throws with
// the path and the reason on failure); stop() drains everything left and closes. Every record
// pushed before stop() is on disk after it. An empty path: no file (the records only go to the
// tap). With a tap (set_tap before start) the records also go there, and the writer wakes every
// tap->poll_ns.
class TelemetryWriter {
public:
    TelemetryWriter(fw::TelemetryRing& ring, std::string path);
    void set_tap(RecordTap* tap);
    ~TelemetryWriter();
    void start();
    void stop();
    std::uint64_t written() const noexcept { return written_.load(); }
    bool io_error() const noexcept { return io_error_.load(); }

private:
    void run();
    std::size_t drain();
    fw::TelemetryRing& ring_;
    std::string path_;
    RecordTap* tap_ = nullptr;
    std::unique_ptr<fw::TimingHistogram> lateness_, compute_;  // with a tap
    std::FILE* f_ = nullptr;
    std::unique_ptr<char[]> file_buf_;  // stdio buffer, outlives f_
    std::thread th_;
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> written_{0};
    std::atomic<bool> io_error_{false};
};

}  // namespace ddmr::host
