// `ddmr bench`: the timing benchmarks (bench/bench.hpp, docs/benchmarks.md). The command line
// is parsed in tools/src/cli.cpp.
//
// Benchmarks measure; they never judge. Exit code 0 when the measurement ran, 1 when it could
// not (cyclictest missing or failing, a backend that would not start), 2 for bad usage.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddmr/bench/bench.hpp"
#include "ddmr/drivers/protocol.hpp"
#include "ddmr/firmware/timing.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/backends.hpp"
#include "ddmr/host/dds_producer.hpp"
#include "ddmr/host/io.hpp"
#include "ddmr/host/paths.hpp"
#include "ddmr/host/realtime.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/linux/monotonic_clock.hpp"
#include "ddmr/settings/yaml_reader.hpp"

#ifdef DDMR_WITH_ALLOC_COUNTER
#include "alloc_counter.hpp"
#endif

extern char** environ;

namespace ddmr::bench {

using namespace ddmr::settings;
using namespace ddmr::host;

namespace {

std::atomic<bool> g_bench_stop{false};
extern "C" void on_bench_signal(int) { g_bench_stop.store(true); }

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

// ---- the machine ----
std::string read_first_line(const char* path) {
    std::ifstream f(path);
    std::string s;
    std::getline(f, s);
    return s;
}

std::string machine_description() {
    std::string model = "?";
    bool hypervisor = false;
    std::ifstream ci("/proc/cpuinfo");
    for (std::string line; std::getline(ci, line);) {
        if (model == "?" && line.rfind("model name", 0) == 0) model = line.substr(line.find(':') + 2);
        if (line.rfind("flags", 0) == 0 && line.find(" hypervisor") != std::string::npos) hypervisor = true;
    }
    RtSystem& sys = linux_rt_system();
    std::ostringstream o;
    o << "machine: " << sysconf(_SC_NPROCESSORS_ONLN) << " CPUs (" << sys.online_cpus() << "), " << model
      << (hypervisor ? ", virtual machine" : "") << "; kernel " << sys.kernel_release()
      << (sys.preempt_rt() ? " PREEMPT_RT" : " (not PREEMPT_RT)");
    const std::string rt_runtime = read_first_line("/proc/sys/kernel/sched_rt_runtime_us");
    if (!rt_runtime.empty()) o << "; sched_rt_runtime_us " << rt_runtime;
    return o.str();
}

// ---- latency statistics in cyclictest's convention (values truncated to whole µs) ----
struct Stats {
    std::uint64_t n = 0, overflow = 0;
    std::size_t bins = fw::kTimingBins;  // histogram range [us]
    double min_us = 0, mean_us = 0, p50 = 0, p99 = 0, p999 = 0, max_us = 0;
};

Stats stats_from_bins(const std::uint64_t* bins, std::size_t nb, std::uint64_t overflow, double min_us, double mean_us,
                      double max_us) {
    Stats s;
    for (std::size_t i = 0; i < nb; ++i) s.n += bins[i];
    s.n += overflow;
    s.overflow = overflow;
    s.bins = nb;
    s.min_us = min_us;
    s.mean_us = mean_us;
    s.max_us = max_us;
    auto q = [&](double p) {
        const std::int64_t b = fw::percentile_bin(bins, nb, overflow, p);
        return b == -1 ? max_us : b < 0 ? 0.0 : static_cast<double>(b);
    };
    s.p50 = q(0.5);
    s.p99 = q(0.99);
    s.p999 = q(0.999);
    return s;
}

template <std::size_t N>
Stats stats_of(const fw::BasicHistogram<N>& h) {
    return stats_from_bins(h.bins(), N, h.overflow(), static_cast<double>(std::max<std::int64_t>(h.min_ns(), 0) / 1000),
                           h.mean_truncated_us(), static_cast<double>(std::max<std::int64_t>(h.max_ns(), 0) / 1000));
}

std::string stats_row(const std::string& name, const Stats& s) {
    char b[256];
    std::snprintf(
        b, sizeof b, "  %-18s %8.0f %8.1f %8.0f %8.0f %8.0f %8.0f   %llu samples%s\n", name.c_str(), s.min_us,
        s.mean_us, s.p50, s.p99, s.p999, s.max_us, static_cast<unsigned long long>(s.n),
        s.overflow ? (", " + std::to_string(s.overflow) + " >= " + std::to_string(s.bins / 1000) + " ms").c_str() : "");
    return b;
}

std::string ratio(double a, double b) { return b > 0 ? fmt("%8.2f", a / b) : std::string("       -"); }

// ---- cyclictest ----
struct CyclictestRun {
    std::vector<std::uint64_t> bins = std::vector<std::uint64_t>(fw::kTimingBins, 0);
    std::uint64_t overflow = 0, total = 0;
    double min_us = 1e300, max_us = 0, sum_avg = 0;  // sum_avg = Σ avg·samples over slices
    bool any = false;
    void merge_slice(const std::vector<std::uint64_t>& b, std::uint64_t ovf, double mn, double avg, double mx) {
        std::uint64_t n = ovf;
        for (std::size_t i = 0; i < bins.size() && i < b.size(); ++i) {
            bins[i] += b[i];
            n += b[i];
        }
        overflow += ovf;
        total += n;
        min_us = std::min(min_us, mn);
        max_us = std::max(max_us, mx);
        sum_avg += avg * static_cast<double>(n);
        any = true;
    }
    Stats stats() const {
        return stats_from_bins(bins.data(), bins.size(), overflow, any ? min_us : 0,
                               total ? sum_avg / static_cast<double>(total) : 0, max_us);
    }
};

// Runs argv, returns its exit status (-1: could not start) and its stdout+stderr.
int run_capture(const std::vector<std::string>& argv, std::string& out) {
    int fds[2];
    if (pipe(fds) != 0) return -1;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
    posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
    posix_spawn_file_actions_addclose(&fa, fds[0]);
    std::vector<char*> av;
    for (const std::string& a : argv) av.push_back(const_cast<char*>(a.c_str()));
    av.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, av[0], &fa, nullptr, av.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fds[1]);
    if (rc != 0) {
        close(fds[0]);
        out = std::string("cannot start ") + argv[0] + ": " + std::strerror(rc);
        return -1;
    }
    char buf[65536];
    for (;;) {
        const ssize_t n = read(fds[0], buf, sizeof buf);
        if (n > 0) out.append(buf, static_cast<std::size_t>(n));
        else if (n == 0 || errno != EINTR) break;
    }
    close(fds[0]);
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {}
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

// Parses cyclictest -h output (one thread). False if the summary lines are missing.
bool parse_cyclictest(const std::string& text, std::vector<std::uint64_t>& bins, std::uint64_t& overflow, double& mn,
                      double& avg, double& mx) {
    bins.assign(fw::kTimingBins, 0);
    bool have_min = false, have_avg = false, have_max = false, have_ovf = false;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        if (line.empty()) continue;
        if (line[0] >= '0' && line[0] <= '9') {
            unsigned long long b = 0, c = 0;
            if (std::sscanf(line.c_str(), "%llu %llu", &b, &c) == 2 && b < bins.size()) bins[b] += c;
            continue;
        }
        unsigned long long v = 0;
        if (std::sscanf(line.c_str(), "# Min Latencies: %llu", &v) == 1) mn = static_cast<double>(v), have_min = true;
        else if (std::sscanf(line.c_str(), "# Avg Latencies: %llu", &v) == 1)
            avg = static_cast<double>(v), have_avg = true;
        else if (std::sscanf(line.c_str(), "# Max Latencies: %llu", &v) == 1)
            mx = static_cast<double>(v), have_max = true;
        else if (std::sscanf(line.c_str(), "# Histogram Overflows: %llu", &v) == 1) overflow = v, have_ovf = true;
    }
    return have_min && have_avg && have_max && have_ovf;
}

// ---- child processes (the sim-node of bench can, the DDS peer of jitter --dds-traffic) ----
std::string self_exe() {
    std::error_code ec;
    const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::string("ddmr") : p.string();
}

// A child `ddmr <argv...>` that prints "ready" when it is, stopped (SIGTERM, then SIGKILL) when
// this object goes. `name` for the messages.
class ChildProcess {
public:
    ChildProcess(const std::vector<std::string>& args, int priority, std::string name) : name_(std::move(name)) {
        int fds[2];
        if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
        posix_spawn_file_actions_addclose(&fa, fds[0]);
        const std::string exe = self_exe();
        std::vector<std::string> argv{exe};
        argv.insert(argv.end(), args.begin(), args.end());
        std::vector<char*> av;
        for (const std::string& a : argv) av.push_back(const_cast<char*>(a.c_str()));
        av.push_back(nullptr);
        // SCHED_FIFO `priority` when permitted, else as a normal process.
        posix_spawnattr_t at;
        posix_spawnattr_init(&at);
        if (priority > 0) {
            sched_param sp{};
            sp.sched_priority = priority;
            posix_spawnattr_setschedpolicy(&at, SCHED_FIFO);
            posix_spawnattr_setschedparam(&at, &sp);
            posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSCHEDULER);
        }
        int rc = posix_spawn(&pid_, exe.c_str(), &fa, &at, av.data(), environ);
        if (rc == EPERM && priority > 0) {
            posix_spawnattr_setflags(&at, 0);
            rc = posix_spawn(&pid_, exe.c_str(), &fa, &at, av.data(), environ);
            priority_ = 0;
        } else {
            priority_ = priority;
        }
        posix_spawnattr_destroy(&at);
        posix_spawn_file_actions_destroy(&fa);
        close(fds[1]);
        if (rc != 0) {
            close(fds[0]);
            throw std::runtime_error("cannot start " + name_ + ": " + std::string(std::strerror(rc)));
        }
        fd_ = fds[0];
        // Wait for its "ready" line (10 s).
        std::string got;
        const std::int64_t t_end = linux_clock::monotonic_now_ns() + 10'000'000'000LL;
        while (got.find("ready") == std::string::npos) {
            const std::int64_t left = t_end - linux_clock::monotonic_now_ns();
            std::string why;
            if (left <= 0) why = name_ + " did not get ready within 10 s: ";
            pollfd p{fd_, POLLIN, 0};
            if (why.empty() && poll(&p, 1, static_cast<int>(left / 1'000'000) + 1) <= 0) continue;
            char buf[512];
            const ssize_t n = why.empty() ? read(fd_, buf, sizeof buf) : 0;
            if (why.empty() && n <= 0) why = name_ + " ended before it was ready: ";
            if (!why.empty()) {
                shutdown();  // the destructor will not run: the constructor throws
                throw std::runtime_error(why + got);
            }
            got.append(buf, static_cast<std::size_t>(n));
        }
        ready_line_ = got.substr(0, got.find('\n'));
        output_ = got.find('\n') == std::string::npos ? std::string() : got.substr(got.find('\n') + 1);
        // Keep draining its output (a full pipe would stall it) until it ends.
        reader_ = std::thread([this] {
            char buf[512];
            for (;;) {
                const ssize_t n = read(fd_, buf, sizeof buf);
                if (n > 0) {
                    const std::lock_guard<std::mutex> l(m_);
                    output_.append(buf, static_cast<std::size_t>(n));
                } else if (n == 0 || errno != EINTR) break;
            }
        });
    }
    ~ChildProcess() { shutdown(); }
    // It has printed `word` (after its ready line) by now.
    bool printed(const std::string& word) const {
        const std::lock_guard<std::mutex> l(m_);
        return output_.find(word) != std::string::npos;
    }
    // It has ended by itself (its exit status in *status); false while it runs.
    bool ended(int* status) {
        if (pid_ <= 0) return true;
        int st = 0;
        if (waitpid(pid_, &st, WNOHANG) != pid_) return false;
        pid_ = 0;
        if (status != nullptr) *status = st;
        return true;
    }
    // Stops it (SIGTERM, then SIGKILL after 3 s) and returns what it printed after "ready"
    // (its summary line). Idempotent.
    std::string shutdown() {
        if (pid_ > 0) {
            kill(pid_, SIGTERM);
            for (int i = 0; i < 300; ++i) {
                int st = 0;
                if (waitpid(pid_, &st, WNOHANG) == pid_) {
                    pid_ = 0;
                    break;
                }
                linux_clock::sleep_for_ns(10'000'000);
            }
            if (pid_ > 0) {
                kill(pid_, SIGKILL);
                waitpid(pid_, nullptr, 0);
                pid_ = 0;
            }
        }
        if (reader_.joinable()) reader_.join();  // EOF: the child is gone
        if (fd_ >= 0) close(fd_);
        fd_ = -1;
        return output_;
    }
    const std::string& ready_line() const { return ready_line_; }
    int priority() const { return priority_; }

private:
    pid_t pid_ = 0;
    int priority_ = 0;
    int fd_ = -1;
    std::string name_;
    std::string ready_line_;
    mutable std::mutex m_;  // output_ (the reader thread appends)
    std::string output_;
    std::thread reader_;
};

// ---- the command-to-torque latency (jitter --dds-traffic; docs/benchmarks.md) ----
// The telemetry columns it needs, by name.
struct LatencyColumns {
    std::vector<double> t, lateness, compute, io, v_traj, tau_r, tau_l;
};
LatencyColumns load_latency_columns(const std::string& file) {
    LatencyColumns c;
    std::ifstream f(file);
    std::string line;
    if (!std::getline(f, line)) throw std::runtime_error(file + ": no header");
    std::vector<std::string> names;
    {
        std::stringstream hs(line);
        for (std::string h; std::getline(hs, h, ',');) names.push_back(h.substr(0, h.find('[')));
    }
    const auto col = [&](const char* n) -> std::size_t {
        for (std::size_t i = 0; i < names.size(); ++i)
            if (names[i] == n) return i;
        throw std::runtime_error(file + ": no column " + n);
    };
    const std::size_t it = col("t"), il = col("lateness"), ic = col("compute_time"), ii = col("io_time"),
                      iv = col("v_traj"), ir = col("tau_r"), ilft = col("tau_l");
    std::vector<double> row;
    while (std::getline(f, line)) {
        row.clear();
        std::stringstream ls(line);
        for (std::string cell; std::getline(ls, cell, ',');) row.push_back(std::strtod(cell.c_str(), nullptr));
        if (row.size() < names.size()) continue;
        c.t.push_back(row[it]);
        c.lateness.push_back(row[il]);
        c.compute.push_back(row[ic]);
        c.io.push_back(row[ii]);
        c.v_traj.push_back(row[iv]);
        c.tau_r.push_back(row[ir]);
        c.tau_l.push_back(row[ilft]);
    }
    return c;
}

struct VelocityStep {
    std::int64_t write_ns = 0;  // CLOCK_MONOTONIC, just before the peer's dds_write
    double v = 0.0;
};
struct LatencySample {
    std::int64_t write_ns = 0;
    double wake_us = 0.0;    // write -> the wake-up of the first cycle whose reference v moved
    double torque_us = 0.0;  // write -> the end of that cycle's torque write (wake + I/O + compute)
    bool torque_changed = false;
};

// For each step: the first cycle that woke after the write (its wake-up: t0 + t + lateness); the
// reference must have been at rest on the previous value there (else the sample is discarded:
// the previous step had not settled); the responding cycle is the first from there whose v_traj
// (the live reference's v) leaves that value.
void match_steps(const LatencyColumns& c, std::int64_t t0_ns, const std::vector<VelocityStep>& steps,
                 std::vector<LatencySample>& out, std::uint64_t& discarded) {
    std::size_t j = 0;
    double prev_v = 0.0;
    for (const VelocityStep& s : steps) {
        const double tw = static_cast<double>(s.write_ns - t0_ns) * 1e-9;  // on the cycle's time
        const double before = prev_v;
        prev_v = s.v;
        while (j < c.t.size() && c.t[j] + c.lateness[j] < tw) ++j;
        if (j < 2 || j >= c.t.size()) {
            ++discarded;
            continue;
        }
        if (c.v_traj[j - 1] != before || c.v_traj[j - 2] != before) {  // not at rest on the old value
            ++discarded;
            continue;
        }
        std::size_t r = j;
        while (r < c.t.size() && c.v_traj[r] == before && c.t[r] < tw + 0.5) ++r;
        if (r >= c.t.size() || c.v_traj[r] == before) {
            ++discarded;
            continue;
        }
        LatencySample ls;
        ls.write_ns = s.write_ns;
        const double wake = c.t[r] + c.lateness[r];
        ls.wake_us = (wake - tw) * 1e6;
        ls.torque_us = (wake + c.io[r] + c.compute[r] - tw) * 1e6;
        ls.torque_changed = c.tau_r[r] != c.tau_r[r - 1] || c.tau_l[r] != c.tau_l[r - 1];
        out.push_back(ls);
    }
}

// Nearest-rank percentile of a sorted vector.
double pct(const std::vector<double>& v, double p) {
    if (v.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k > 0 ? k - 1 : 0)];
}

// ---- jitter ----
// A configuration file that takes `base` and sets what the benchmark needs.
std::string write_bench_config(const std::string& dir, const std::string& base, const std::string& overrides) {
    std::filesystem::create_directories(dir);
    const std::string p = (std::filesystem::path(dir) / "bench-config.yaml").string();
    std::ofstream f(p);
    f << "# written by ddmr bench\nbase: " << std::filesystem::absolute(base).string() << "\n" << overrides;
    if (!f) throw std::runtime_error(p + ": cannot write");
    return p;
}

RunHooks bench_hooks() {
    RunHooks h;
    h.stop = &g_bench_stop;
#ifdef DDMR_WITH_ALLOC_COUNTER
    h.allocations_this_thread = &ddmr::test::allocations_this_thread;
    h.mirror_allocations = &ddmr::test::mirror_this_thread;
#endif
    return h;
}

// One way of running the loop, measured slice by slice.
struct LoopVariant {
    std::string name;  // report row
    std::string slug;  // CSV column
    AppConfig cfg;
    bool dds = false;
    std::unique_ptr<fw::TimingHistogram> wake = std::make_unique<fw::TimingHistogram>();
    std::unique_ptr<fw::TimingHistogram> compute = std::make_unique<fw::TimingHistogram>();
    std::unique_ptr<fw::TimingHistogram> io = std::make_unique<fw::TimingHistogram>();
    std::uint64_t overruns = 0, cycles = 0, allocs = 0;
    bool counted = false;
    std::string faults;
};

// The loop with dds.enabled while the DDS peer process loads it; the peer's velocity steps and
// its counts line. Throws std::runtime_error when the peer does not arm the loop.
RunResult run_with_dds_peer(const AppConfig& cfg, RunHooks hooks, const BenchJitterOptions& o, double seconds,
                            std::vector<VelocityStep>& steps, std::string& counts) {
    BenchDdsPeerOptions po;
    std::vector<std::string> args{"bench",         "dds-peer",
                                  "--domain",      std::to_string(o.dds_domain),
                                  "--cmd-rate",    fmt("%.9g", o.dds_cmd_hz),
                                  "--path-rate",   fmt("%.9g", o.dds_path_hz),
                                  "--step",        fmt("%.9g", po.step_v_m_s),
                                  "--hold",        fmt("%.9g", po.hold_s),
                                  "--hold-jitter", fmt("%.9g", po.hold_jitter_s),
                                  "--seconds",     fmt("%.3f", seconds + 60.0)};
    ChildProcess peer(args, 0, "the DDS peer (ddmr bench dds-peer)");  // SCHED_OTHER, as a ROS 2 node would run
    std::unique_ptr<LiveProducer> producer = make_dds_producer(cfg);
    std::atomic<bool> local_stop{false}, done{false};
    hooks.stop = &local_stop;
    hooks.live_producer = producer.get();
    // Until it has armed the loop (30 s at most), and the signals.
    std::thread watchdog([&] {
        const std::int64_t give_up = linux_clock::monotonic_now_ns() + 30'000'000'000LL;
        bool armed = false;
        while (!done.load()) {
            if (g_bench_stop.load()) local_stop = true;
            if (!armed) armed = peer.printed("armed");
            if (!armed && (linux_clock::monotonic_now_ns() > give_up || peer.printed("error"))) local_stop = true;
            linux_clock::sleep_for_ns(10'000'000);
        }
    });
    RunResult r;
    try {
        r = run(cfg, hooks);
    } catch (...) {
        done = true;
        watchdog.join();
        throw;
    }
    done = true;
    watchdog.join();
    const std::string out = peer.shutdown();
    if (!r.live_armed && !g_bench_stop.load())
        throw std::runtime_error("the DDS peer did not arm the loop within 30 s: " + out.substr(0, 1000));
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) {
        long long ns = 0;
        double v = 0.0;
        if (std::sscanf(line.c_str(), "step %lld %lf", &ns, &v) == 2) steps.push_back({ns, v});
        else if (line.rfind("counts ", 0) == 0) counts = line.substr(7);
    }
    return r;
}

// One rate of `ddmr bench jitter`: its schedule, what each slice measured, the report's rows.
struct JitterRate {
    double rate = 0.0;  // [Hz]
    long period_us = 0;
    int slices = 0;
    long loops = 0;        // cycles per slice, loop and cyclictest alike
    double slice_s = 0.0;  // [s]
    std::vector<LoopVariant> variants;
    CyclictestRun ct;
    bool fifo_ok = true, mlock_ok = true;  // cyclictest gets what the loop got
    std::vector<LatencySample> latency;    // DDS: command to torque
    std::uint64_t discarded = 0, steps_sent = 0;
    std::string peer_counts;
};

// The loop's configuration(s) at this rate: one loop, or (--dds-traffic) the same live
// configuration twice, only the DDS interface (and the peer) differing.
std::vector<LoopVariant> jitter_variants(const BenchJitterOptions& o, double rate, double slice_s) {
    const auto overrides = [&](const std::string& dir) {
        std::ostringstream ov;
        ov << "loop: {rate_hz: " << rate << ", duration_s: " << fmt("%.9g", slice_s)
           << ", realtime: true}\nbackend: sim\n"
           << "output: {telemetry: " << (o.dds_traffic ? "true" : "false") << ", dir: " << dir << "}\n"
           << "realtime: {sched_fifo_priority: " << o.priority
           << ", mlockall: true, prefault_stack_kb: 256, cpu_affinity: [" << (o.cpu >= 0 ? std::to_string(o.cpu) : "")
           << "], required: false}\n"
           << "supervisor: {overrun_budget: -1}\n";
        return ov.str();
    };
    std::vector<LoopVariant> variants;
    if (!o.dds_traffic) {
        LoopVariant v;
        v.name = "loop";
        v.slug = "loop";
        v.cfg = load_app_config(write_bench_config(o.out, o.config, overrides(o.out)));
        variants.push_back(std::move(v));
    } else {
        const std::string off = (std::filesystem::path(o.out) / "dds-off").string();
        const std::string on = (std::filesystem::path(o.out) / "dds-on").string();
        LoopVariant a;
        a.name = "loop, no DDS";
        a.slug = "loop_no_dds";
        a.cfg = load_app_config(write_bench_config(
            off, o.config, overrides(off) + "live: {enabled: true, start_disarmed: false}\ndds: {enabled: false}\n"));
        LoopVariant b;
        b.name = "loop, DDS traffic";
        b.slug = "loop_dds";
        b.dds = true;
        b.cfg = load_app_config(write_bench_config(on, o.config,
                                                   overrides(on) +
                                                       "live: {enabled: true, start_disarmed: true}\n"
                                                       "dds: {enabled: true, interface: lo, peers: 127.0.0.1, "
                                                       "multicast: false, domain_id: " +
                                                       std::to_string(o.dds_domain) + "}\n"));
        variants.push_back(std::move(a));
        variants.push_back(std::move(b));
    }
    for (LoopVariant& v : variants) host::validate_backend_config(v.cfg);
    return variants;
}

// One slice of every loop variant; the real-time report said once (`warned`).
template <class Say>
void run_loop_slice(const BenchJitterOptions& o, int slice, JitterRate& jr, bool& warned, Say&& say) {
    for (LoopVariant& v : jr.variants) {
        RunHooks hooks = bench_hooks();
        if (!warned)
            hooks.warn = [](const std::string& w) { std::fprintf(stderr, "ddmr bench: real-time: %s\n", w.c_str()); };
        std::vector<VelocityStep> steps;
        const RunResult r =
            v.dds ? run_with_dds_peer(v.cfg, hooks, o, jr.slice_s, steps, jr.peer_counts) : run(v.cfg, hooks);
        if (!warned) {
            say(r.realtime.format("  "));
            warned = true;
        }
        for (const RtSettingReport& rs : r.realtime.settings) {
            if (rs.name == "sched_fifo_priority" && rs.status == RtStatus::refused) jr.fifo_ok = false;
            if (rs.name == "mlockall" && rs.status == RtStatus::refused) jr.mlock_ok = false;
        }
        if (r.timing) {
            v.wake->merge(r.timing->wake_latency);
            v.compute->merge(r.timing->compute);
            v.io->merge(r.timing->io);
        }
        v.overruns += r.exec.overruns;
        v.cycles += r.exec.cycles;
        v.allocs += r.cycle_allocations;
        v.counted = r.allocations_counted;
        if (r.state == fw::SupervisorState::fault)
            v.faults += std::string(" slice ") + std::to_string(slice) + ": " + fw::to_string(r.fault);
        if (v.dds && !r.telemetry_path.empty()) {
            jr.steps_sent += steps.size();
            match_steps(load_latency_columns(r.telemetry_path), r.t0_clock_ns, steps, jr.latency, jr.discarded);
        }
        if (g_bench_stop.load()) break;
    }
}

// One slice of cyclictest: the same period / priority / cycles / memory locking / CPU, the
// system as is. False (said on stderr) when it failed.
bool run_cyclictest_slice(const BenchJitterOptions& o, JitterRate& jr) {
    std::vector<std::string> argv{o.cyclictest,
                                  "-q",
                                  "-t1",
                                  "-i",
                                  std::to_string(jr.period_us),
                                  "-l",
                                  std::to_string(jr.loops),
                                  "-h",
                                  std::to_string(fw::kTimingBins),
                                  "--default-system"};
    if (jr.fifo_ok) argv.insert(argv.end(), {"-p", std::to_string(o.priority), "--policy=fifo"});
    else argv.insert(argv.end(), {"-p", "0", "--policy=other"});
    if (jr.mlock_ok) argv.emplace_back("-m");
    if (o.cpu >= 0) argv.insert(argv.end(), {"-a", std::to_string(o.cpu)});
    std::string out;
    const int rc = run_capture(argv, out);
    std::vector<std::uint64_t> bins;
    std::uint64_t ovf = 0;
    double mn = 0, avg = 0, mx = 0;
    if (rc != 0 || !parse_cyclictest(out, bins, ovf, mn, avg, mx)) {
        std::string cmd;
        for (const std::string& a : argv) cmd += a + " ";
        std::fprintf(stderr, "ddmr bench jitter: cyclictest failed (exit %d): %s\n%s\n", rc, cmd.c_str(),
                     out.substr(0, 2000).c_str());
        return false;
    }
    jr.ct.merge_slice(bins, ovf, mn, avg, mx);
    return true;
}

// The DDS rows of a rate: command-to-torque latency, its CSV, and the summary's row.
void dds_latency_report(const BenchJitterOptions& o, const JitterRate& jr, const std::vector<Stats>& ls,
                        std::ostringstream& t, std::string& dds_rows) {
    std::vector<double> wake, torque;
    std::size_t changed = 0;
    for (const LatencySample& l : jr.latency) {
        wake.push_back(l.wake_us);
        torque.push_back(l.torque_us);
        changed += l.torque_changed ? 1 : 0;
    }
    std::sort(wake.begin(), wake.end());
    std::sort(torque.begin(), torque.end());
    t << "  command to torque [us] (cmd_vel v steps of " << fmt("%g", BenchDdsPeerOptions{}.step_v_m_s)
      << " m/s written by the peer, " << jr.latency.size() << " samples of " << jr.steps_sent << " steps, "
      << jr.discarded << " discarded: reference not at rest, or after the loop)\n";
    t << "                            p50      p99      max\n";
    t << "    to the cycle's wake-up" << fmt("%9.0f", pct(wake, 0.5)) << fmt("%9.0f", pct(wake, 0.99))
      << fmt("%9.0f", wake.empty() ? 0.0 : wake.back()) << "   (the first cycle whose reference v moves)\n";
    t << "    to its torque written " << fmt("%9.0f", pct(torque, 0.5)) << fmt("%9.0f", pct(torque, 0.99))
      << fmt("%9.0f", torque.empty() ? 0.0 : torque.back()) << "   (that cycle's wake-up + I/O + compute)\n";
    t << "    that cycle's torque differs from the cycle before in " << changed << " of " << jr.latency.size()
      << " samples\n";
    t << "  peer (last slice): " << jr.peer_counts << "\n";
    const std::string lcsv = (std::filesystem::path(o.out) / ("latency-" + fmt("%.0f", jr.rate) + ".csv")).string();
    std::ofstream lf(lcsv);
    lf << "write_mono_ns,to_wake_us,to_torque_us,torque_changed\n";
    for (const LatencySample& l : jr.latency)
        lf << l.write_ns << "," << l.wake_us << "," << l.torque_us << "," << (l.torque_changed ? 1 : 0) << "\n";
    dds_rows += fmt("  %6.0f Hz ", jr.rate) + fmt("%8.0f", ls[0].p50) + fmt("%8.0f", ls[1].p50) +
                ratio(ls[1].p50, ls[0].p50) + fmt("%8.0f", ls[0].p99) + fmt("%8.0f", ls[1].p99) +
                ratio(ls[1].p99, ls[0].p99) + fmt("%8.0f", ls[0].max_us) + fmt("%8.0f", ls[1].max_us) +
                ratio(ls[1].max_us, ls[0].max_us) + fmt("  %6.0f", pct(torque, 0.5)) + fmt("%8.0f", pct(torque, 0.99)) +
                "\n";
}

// A rate's table: wake-up latency per variant and cyclictest, their ratios, compute and I/O,
// cycles, overruns and allocations (and the DDS rows).
std::string jitter_table(const BenchJitterOptions& o, const JitterRate& jr, const std::vector<Stats>& ls,
                         const Stats& cs, std::string& dds_rows) {
    const auto ratio_row = [&](const std::string& name, const Stats& a, const Stats& b) {
        char nb[32];
        std::snprintf(nb, sizeof nb, "  %-18s", name.c_str());
        return std::string(nb) + ratio(a.min_us, b.min_us) + " " + ratio(a.mean_us, b.mean_us) + " " +
               ratio(a.p50, b.p50) + " " + ratio(a.p99, b.p99) + " " + ratio(a.p999, b.p999) + " " +
               ratio(a.max_us, b.max_us) + "\n";
    };
    std::ostringstream t;
    t << "  wake-up latency [us]    min     mean      p50      p99    p99.9      max\n";
    for (std::size_t i = 0; i < jr.variants.size(); ++i) t << stats_row(jr.variants[i].name, ls[i]);
    t << stats_row("cyclictest", cs);
    if (o.dds_traffic) {
        t << ratio_row("DDS / no DDS", ls[1], ls[0]);
        t << ratio_row("no DDS / cyclictest", ls[0], cs);
    } else {
        t << ratio_row("loop/cyclictest", ls[0], cs);
    }
    for (const LoopVariant& v : jr.variants) {
        t << "  " << v.name << ": compute " << format_timing_stats(*v.compute) << "\n";
        t << "  " << v.name << ": I/O     " << format_timing_stats(*v.io) << "\n";
        t << "  " << v.name << ": " << v.cycles << " cycles, " << v.overruns << " overruns (wake-ups >= 1 period late)";
        if (v.counted) t << ", " << v.allocs << " heap allocations in the loop";
        if (!v.faults.empty()) t << "; ended early:" << v.faults;
        t << "\n";
    }
    if (o.dds_traffic) dds_latency_report(o, jr, ls, t, dds_rows);
    return t.str();
}

// The histograms, for plots: bin [us], a count per loop variant, cyclictest's.
void write_jitter_csv(const BenchJitterOptions& o, const JitterRate& jr) {
    const std::string csv = (std::filesystem::path(o.out) / ("jitter-" + fmt("%.0f", jr.rate) + ".csv")).string();
    std::ofstream f(csv);
    f << "latency_us";
    for (const LoopVariant& v : jr.variants) f << "," << v.slug;
    f << ",cyclictest\n";
    std::size_t last = 0;
    for (std::size_t i = 0; i < fw::kTimingBins; ++i) {
        bool any = jr.ct.bins[i] != 0;
        for (const LoopVariant& v : jr.variants) any = any || v.wake->bin(i) != 0;
        if (any) last = i;
    }
    for (std::size_t i = 0; i <= last; ++i) {
        f << i;
        for (const LoopVariant& v : jr.variants) f << "," << v.wake->bin(i);
        f << "," << jr.ct.bins[i] << "\n";
    }
    f << "overflow";
    for (const LoopVariant& v : jr.variants) f << "," << v.wake->overflow();
    f << "," << jr.ct.overflow << "\n";
}

int run_jitter(const BenchJitterOptions& o) {
    std::filesystem::create_directories(o.out);
    if (access(o.cyclictest.c_str(), X_OK) != 0) {
        std::fprintf(
            stderr,
            "ddmr bench jitter: %s: not found or not executable (Debian package rt-tests; or --cyclictest PATH)\n",
            o.cyclictest.c_str());
        return 1;
    }
    std::ostringstream report;
    auto say = [&](const std::string& s) {
        std::fputs(s.c_str(), stdout);
        std::fflush(stdout);
        report << s;
    };
    say("ddmr bench jitter: the loop (real-time clock, simulated robot in-process, " + o.config + ") vs cyclictest\n");
    if (o.dds_traffic)
        say("DDS traffic: the loop as a live run without the DDS interface, and with dds.enabled (domain " +
            std::to_string(o.dds_domain) +
            ", loopback) while a peer process (ddmr bench dds-peer, SCHED_OTHER) publishes " + "cmd_vel at " +
            fmt("%.0f", o.dds_cmd_hz) + " Hz and paths of 256 poses at " + fmt("%g", o.dds_path_hz) +
            " Hz and reads odom, tf, joint_states, diagnostics and ddmr/record\n");
    say(machine_description() + "\n");
    bool warned = false;
    std::string summary_rows, dds_rows;
    for (double rate : o.rates) {
        JitterRate jr;
        jr.rate = rate;
        jr.period_us = static_cast<long>(std::llround(1e6 / rate));
        jr.slices = o.slices > 0 ? o.slices : std::max(1, std::min(10, static_cast<int>(o.seconds / 3.0)));
        jr.loops = static_cast<long>(std::llround(o.seconds * rate / jr.slices));
        if (jr.loops < 1) throw UsageError("--seconds: too short for " + std::to_string(jr.slices) + " slices");
        jr.slice_s = static_cast<double>(jr.loops) / rate;
        jr.variants = jitter_variants(o, rate, jr.slice_s);
        jr.fifo_ok = o.priority > 0;
        say("\n" + fmt("%.0f", rate) + " Hz (period " + std::to_string(jr.period_us) + " us): " +
            std::to_string(jr.slices) + " x (" + (o.dds_traffic ? "loop without DDS, loop with DDS traffic" : "loop") +
            " " + std::to_string(jr.loops) + " cycles each, then cyclictest " + std::to_string(jr.loops) +
            " cycles), " + (o.priority > 0 ? "SCHED_FIFO " + std::to_string(o.priority) : std::string("SCHED_OTHER")) +
            (o.cpu >= 0 ? ", CPU " + std::to_string(o.cpu) : std::string(", any CPU")) + ", mlockall\n");
        for (int s = 0; s < jr.slices && !g_bench_stop.load(); ++s) {
            run_loop_slice(o, s, jr, warned, say);
            if (g_bench_stop.load()) break;
            if (!run_cyclictest_slice(o, jr)) return 1;
        }
        const Stats cs = jr.ct.stats();
        std::vector<Stats> ls;
        for (const LoopVariant& v : jr.variants) ls.push_back(stats_of(*v.wake));
        say(jitter_table(o, jr, ls, cs, dds_rows));
        summary_rows += fmt("  %6.0f Hz ", rate) + fmt("%8.1f", ls[0].mean_us) + fmt("%8.1f", cs.mean_us) +
                        ratio(ls[0].mean_us, cs.mean_us) + fmt("%8.0f", ls[0].p99) + fmt("%8.0f", cs.p99) +
                        ratio(ls[0].p99, cs.p99) + fmt("%8.0f", ls[0].max_us) + fmt("%8.0f", cs.max_us) +
                        ratio(ls[0].max_us, cs.max_us) + "\n";
        write_jitter_csv(o, jr);
        if (g_bench_stop.load()) break;
    }
    say(std::string("\nsummary [us], cyct = cyclictest, ratio = ") + (o.dds_traffic ? "loop without DDS" : "loop") +
        " / cyclictest\n"
        "              mean loop    cyct   ratio p99 loop    cyct   ratio max loop    cyct   ratio\n" +
        summary_rows);
    if (o.dds_traffic)
        say("\nDDS traffic [us], wake-up latency without / with DDS and the ratio with / without; command to torque "
            "written\n"
            "               p50 off      on   ratio p99 off      on   ratio max off      on   ratio   c2t p50     "
            "p99\n" +
            dds_rows);
    std::ofstream(std::filesystem::path(o.out) / "jitter.txt") << report.str();
    return 0;
}

// `ddmr bench can`'s configuration: the given one with the driver's own supervision relaxed to
// 1 s (no e-stop on a fault): this measures latency, and a stall of the host must not end the
// measurement (inside UML the guest stalls for tens of ms). --rate: the loop's rate and, for
// ODrive, the drives' encoder rate (one estimate per cycle, as the shipped configurations have at
// 1 kHz). The sim-node gets the same file. The protocol's own relaxation is
// ProtocolDescriptor::bench_overrides. Returns the file written (under o.out).
std::string bench_can_config(const BenchCanOptions& o) {
    const AppConfig given = load_app_config(o.config);
    if (given.backend != "can")
        throw ConfigError(o.config + ": backend is '" + given.backend + "', bench can needs backend: can");
    const std::string proto = given.can["protocol"] ? given.can["protocol"].Scalar() : std::string();
    const drivers::ProtocolDescriptor* p = drivers::find_protocol(proto);
    if (p == nullptr)
        throw ConfigError(o.config + ": can.protocol = '" + proto + "': must be one of " + drivers::protocol_list());
    std::ostringstream ov;
    if (o.rate_hz > 0.0) ov << "loop: {rate_hz: " << o.rate_hz << "}\n";
    ov << p->bench_overrides(o.rate_hz);
    return write_bench_config(o.out, o.config, ov.str());
}

// Send to both wheels' new feedback, per cycle: drain what is there, send the torque frames
// (0 Nm: the wheels stay put), then poll read() (every period/10, at least 20 us) until both
// wheels have a sample received after the send (receive timestamp = read time - age), or 5
// periods pass (a timeout, counted). Histograms of 100 ms at 1 us (inside UML answers take up to
// tens of ms). ODrive's receive stamps do not depend on the poll; a finer one only loads the CPU
// (inside UML every system call is a ptrace round trip of 50-150 us, and a busy guest starves the
// simulated drives).
struct CanLatencyProbe {
    using CanHistogram = fw::BasicHistogram<100000>;
    std::unique_ptr<CanHistogram> by_stamp = std::make_unique<CanHistogram>();
    std::unique_ptr<CanHistogram> by_poll = std::make_unique<CanHistogram>();
    std::uint64_t timeouts = 0, rx_before = 0, fault_cycles = 0;
    hal::LinkStatus last_link{};
    std::uint32_t first_fault_status = 0, first_fault_error = 0;
    std::int64_t first_fault_cycle = -1;
    std::vector<double> csv_rows;  // [us] by receive stamp
    hal::StartResult start{};
    hal::StopResult stop{};  // the drives' stop after the measurement
    bool stopped = false;

    // On the measuring thread, after its set-up: start() and the first cycle back to back.
    void measure(hal::WheelDrives& drives, std::uint64_t n, std::int64_t period_ns) {
        linux_clock::MonotonicClock clock;
        const std::int64_t poll_sleep_ns = std::max<std::int64_t>(20'000, period_ns / 10);
        start = drives.start();
        if (!start.ok) return;
        hal::DriveFeedback fb{};
        const hal::TorqueCommand cmd{};
        std::int64_t deadline = clock.now_ns();
        for (std::uint64_t k = 0; k < n && !g_bench_stop.load(); ++k) {
            std::int64_t now = clock.wait_until(deadline);
            last_link = drives.read(now, fb);
            note_fault(fb, k);
            std::uint32_t seq[2] = {fb.wheel[0].sequence, fb.wheel[1].sequence};
            const std::int64_t t_send = clock.now_ns();
            drives.write(t_send, cmd);
            std::int64_t got_stamp[2] = {-1, -1}, got_poll[2] = {-1, -1};
            for (;;) {
                now = clock.now_ns();
                drives.read(now, fb);
                for (int w = 0; w < 2; ++w) {
                    if (got_stamp[w] >= 0 || fb.wheel[w].sequence == seq[w]) continue;
                    const std::int64_t stamp = now - fb.wheel[w].age_ns;
                    if (stamp < t_send) {  // arrived between the drain and the send: not an answer
                        seq[w] = fb.wheel[w].sequence;
                        ++rx_before;
                        continue;
                    }
                    got_stamp[w] = stamp - t_send;
                    got_poll[w] = now - t_send;
                }
                if (got_stamp[0] >= 0 && got_stamp[1] >= 0) break;
                if (now - t_send > 5 * period_ns) break;
                linux_clock::sleep_for_ns(poll_sleep_ns);
            }
            if (got_stamp[0] >= 0 && got_stamp[1] >= 0) {
                const std::int64_t st = std::max(got_stamp[0], got_stamp[1]);
                by_stamp->add(st);
                by_poll->add(std::max(got_poll[0], got_poll[1]));
                csv_rows.push_back(static_cast<double>(st) * 1e-3);
            } else {
                ++timeouts;
            }
            deadline += period_ns;
            const std::int64_t after = clock.now_ns();
            if (after > deadline) deadline += ((after - deadline) / period_ns + 1) * period_ns;  // re-phase
        }
        stop = drives.stop();
        stopped = true;
    }
    // The driver's diagnosis, kept for the report.
    void note_fault(const hal::DriveFeedback& fb, std::uint64_t k) {
        if (!fb.wheel[0].fault && !fb.wheel[1].fault) return;
        ++fault_cycles;
        if (first_fault_cycle >= 0) return;
        const int w = fb.wheel[0].fault ? 0 : 1;
        first_fault_cycle = static_cast<std::int64_t>(k);
        first_fault_status = fb.wheel[w].status;
        first_fault_error = fb.wheel[w].error;
    }
    std::string table() const {
        const Stats s = stats_of(*by_stamp), p = stats_of(*by_poll);
        std::ostringstream t;
        t << "  send -> both wheels' new feedback [us]   min     mean      p50      p99    p99.9      max\n";
        t << stats_row("by receive stamp", s) << stats_row("as seen by read()", p);
        t << "  " << timeouts << " cycles without both answers within 5 periods; " << rx_before
          << " samples arrived between the drain and the send (not counted as answers)\n";
        t << "  link: tx dropped " << last_link.tx_dropped << ", rx ignored " << last_link.rx_ignored << "; "
          << fault_cycles << " cycles with a drive fault reported";
        if (first_fault_cycle >= 0)
            t << " (first at cycle " << first_fault_cycle << ": status " << first_fault_status << ", error 0x"
              << std::hex << first_fault_error << std::dec << ")";
        t << "\n";
        return t.str();
    }
};

int run_can(const BenchCanOptions& o) {
    const std::string config = bench_can_config(o);
    AppConfig cfg = load_app_config(config);
    host::validate_backend_config(cfg);
    cfg.rt.sched_fifo_priority = o.priority;
    cfg.rt.mlockall = true;
    if (cfg.rt.prefault_stack_kb == 0) cfg.rt.prefault_stack_kb = 256;
    std::filesystem::create_directories(o.out);
    std::ostringstream report;
    auto say = [&](const std::string& s) {
        std::fputs(s.c_str(), stdout);
        std::fflush(stdout);
        report << s;
    };
    const auto period_ns = static_cast<std::int64_t>(std::llround(cfg.cycle.dt_s * 1e9));  // the cycle's one dt
    const auto n = static_cast<std::uint64_t>(std::llround(o.seconds * cfg.rate_hz));
    say("ddmr bench can: " + o.config + (config != o.config ? " (as " + config + ")" : std::string()) + ", " +
        fmt("%.0f", cfg.rate_hz) + " Hz, " + std::to_string(n) + " cycles\n");
    say(machine_description() + "\n");
    const char* path = std::getenv("CAN_RUN_PATH");
    if (path != nullptr) say(std::string("CAN stack: tests/hil/can-run, path ") + path + "\n");

    std::unique_ptr<ChildProcess> node;
    if (o.sim_node) {
        std::vector<std::string> args{"sim-node",
                                      "--config",
                                      config,
                                      "--duration",
                                      fmt("%.3f", o.seconds + 15.0),
                                      "--out",
                                      (std::filesystem::path(o.out) / "sim-node").string()};
        if (o.node_rate_hz > 0.0) args.insert(args.end(), {"--rate", fmt("%.9g", o.node_rate_hz)});
        node = std::make_unique<ChildProcess>(args, o.node_priority, "sim-node");
        say(node->ready_line() +
            (node->priority() > 0 ? " [SCHED_FIFO " + std::to_string(node->priority()) + "]"
                                  : std::string(" [SCHED_OTHER]")) +
            "\n");
    }
    RunHooks hooks;
    host::install_backends(hooks);
    std::unique_ptr<hal::WheelDrives> drives = hooks.make_can_backend(cfg);
    CanLatencyProbe probe;
    probe.csv_rows.reserve(n);
    const CycleThreadResult ct =
        run_on_cycle_thread(cfg.rt, linux_rt_system(), [&] { probe.measure(*drives, n, period_ns); });
    if (probe.stopped && !probe.stop.confirmed) say("bench: " + format_stop_line(probe.stop) + "\n");
    if (node) {
        std::string tail = node->shutdown();
        while (!tail.empty() && tail.back() == '\n') tail.pop_back();
        if (!tail.empty()) say(tail.substr(tail.rfind('\n') == std::string::npos ? 0 : tail.rfind('\n') + 1) + "\n");
        node.reset();
    }
    say(ct.report.format("  "));
    if (!ct.ran) {
        std::fprintf(stderr, "ddmr bench can: %s\n", ct.error.c_str());
        return 1;
    }
    if (!probe.start.ok) {
        std::fprintf(stderr, "ddmr bench can: backend start-up failed: %s\n", probe.start.message);
        return 1;
    }
    say(std::string("drives started: ") + probe.start.message + "\n");
    say(probe.table());
    std::ofstream f(std::filesystem::path(o.out) / "can.csv");
    f << "latency_us\n";
    for (double v : probe.csv_rows) f << v << "\n";
    std::ofstream(std::filesystem::path(o.out) / "can.txt") << report.str();
    return 0;
}

}  // namespace

int run_bench(const BenchOptions& opt) {
    std::signal(SIGINT, on_bench_signal);
    std::signal(SIGTERM, on_bench_signal);
    try {
        switch (opt.which) {
            case Benchmark::micro: {
#ifdef DDMR_BENCH_MICRO_EXE
                std::vector<char*> av;
                std::string exe =
                    executable_dir() + "/" DDMR_BENCH_MICRO_EXE;  // relative to ddmr (bench/CMakeLists.txt)
                av.push_back(exe.data());
                std::vector<std::string> copy = opt.micro_args;
                for (std::string& a : copy) av.push_back(a.data());
                av.push_back(nullptr);
                execv(exe.c_str(), av.data());
                std::fprintf(stderr, "ddmr bench micro: cannot run %s: %s\n", exe.c_str(), std::strerror(errno));
                return 1;
#else
                std::fprintf(stderr, "ddmr bench micro: built without the benchmarks (DDMR_BUILD_BENCH=OFF)\n");
                return 1;
#endif
            }
            case Benchmark::jitter: return run_jitter(opt.jitter);
            case Benchmark::can: return run_can(opt.can);
            case Benchmark::dds_peer: return run_dds_bench_peer(opt.dds_peer);
        }
        return 2;
    } catch (const UsageError& e) {
        std::fprintf(stderr, "ddmr bench: %s\n(see 'ddmr bench --help')\n", e.what());
        return 2;
    } catch (const ConfigError& e) {
        std::fprintf(stderr, "ddmr bench: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr bench: %s\n", e.what());
        return 1;
    }
}

}  // namespace ddmr::bench
