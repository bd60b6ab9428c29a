#include "ddmr/host/io.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "ddmr/linux/monotonic_clock.hpp"

namespace ddmr::host {

std::string trim(const std::string& s) {
    const auto a = s.find_first_not_of(" \t\r");
    if (a == std::string::npos) return "";
    const auto b = s.find_last_not_of(" \t\r");
    return s.substr(a, b - a + 1);
}

bool parse_double(const std::string& s, double& out) {
    const std::string t = trim(s);
    if (t.empty()) return false;
    const char* b = t.data();
    const char* e = t.data() + t.size();
    if (*b == '+') ++b;
    auto [p, ec] = std::from_chars(b, e, out);
    return ec == std::errc() && p == e;
}

std::vector<Eigen::Vector2d> parse_waypoints_csv(const std::string& text, const std::string& name) {
    std::vector<Eigen::Vector2d> pts;
    std::istringstream in(text);
    std::string line;
    int row = 0;
    bool first_content = true;
    while (std::getline(in, line)) {
        ++row;
        const std::string t = trim(line);
        if (t.empty() || t[0] == '#') continue;
        const auto comma = t.find(',');
        if (first_content) {
            first_content = false;
            if (comma != std::string::npos && trim(t.substr(0, comma)) == "x" && trim(t.substr(comma + 1)) == "y")
                continue;  // header
        }
        if (comma == std::string::npos || t.find(',', comma + 1) != std::string::npos)
            throw InputError(name + ": row " + std::to_string(row) + ": expected 2 columns \"x,y\", got \"" + t + "\"");
        double x = 0.0, y = 0.0;
        if (!parse_double(t.substr(0, comma), x) || !parse_double(t.substr(comma + 1), y))
            throw InputError(name + ": row " + std::to_string(row) + ": not two numbers: \"" + t + "\"");
        if (!std::isfinite(x) || !std::isfinite(y))
            throw InputError(name + ": row " + std::to_string(row) + ": non-finite coordinate: \"" + t + "\"");
        if (!pts.empty() && (pts.back() - Eigen::Vector2d(x, y)).norm() < 1e-9)
            throw InputError(name + ": row " + std::to_string(row) + ": repeats the previous waypoint");
        if (pts.size() == fw::kMaxWaypoints)
            throw InputError(name + ": row " + std::to_string(row) + ": more than " +
                             std::to_string(fw::kMaxWaypoints) +
                             " waypoints (the firmware's fixed capacity, fw::kMaxWaypoints)");
        pts.emplace_back(x, y);
    }
    if (pts.size() < 2) throw InputError(name + ": needs at least 2 waypoints, found " + std::to_string(pts.size()));
    return pts;
}

std::vector<Eigen::Vector2d> load_waypoints_csv(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw InputError(path + ": cannot open the waypoint file: " + std::strerror(errno));
    std::stringstream ss;
    ss << f.rdbuf();
    return parse_waypoints_csv(ss.str(), path);
}

std::string telemetry_csv_header() {
    std::string h = "cycle,state,fault,flags";
#define DDMR_HEADER_FIELD(name, unit) h += std::string(",") + #name + "[" + unit + "]";
    DDMR_TELEMETRY_FIELDS(DDMR_HEADER_FIELD)
#undef DDMR_HEADER_FIELD
    return h;
}

std::size_t format_telemetry_row(const fw::Record& r, char* buf, std::size_t cap) {
    char* p = buf;
    char* end = buf + cap;
    auto put_u = [&](std::uint64_t v) {
        auto res = std::to_chars(p, end, v);
        p = res.ptr;
    };
    auto put_d = [&](double v) {
        *p++ = ',';
        auto res = std::to_chars(p, end, v);
        p = res.ptr;
    };
    put_u(r.cycle);
    *p++ = ',';
    put_u(r.state);
    *p++ = ',';
    put_u(r.fault);
    *p++ = ',';
    put_u(r.flags);
#define DDMR_ROW_FIELD(name, unit) put_d(r.name);
    DDMR_TELEMETRY_FIELDS(DDMR_ROW_FIELD)
#undef DDMR_ROW_FIELD
    *p++ = '\n';
    return static_cast<std::size_t>(p - buf);
}

TelemetryWriter::TelemetryWriter(fw::TelemetryRing& ring, std::string path) : ring_(ring), path_(std::move(path)) {}

TelemetryWriter::~TelemetryWriter() {
    if (th_.joinable()) stop();
}

void TelemetryWriter::set_tap(RecordTap* tap) {
    tap_ = tap;
    if (tap_ != nullptr) {
        lateness_ = std::make_unique<fw::TimingHistogram>();
        compute_ = std::make_unique<fw::TimingHistogram>();
    }
}

void TelemetryWriter::start() {
    if (path_.empty()) {  // the tap only
        th_ = std::thread([this] { run(); });
        return;
    }
    f_ = std::fopen(path_.c_str(), "w");
    if (f_ == nullptr) throw std::runtime_error(path_ + ": cannot write the telemetry file: " + std::strerror(errno));
    // 64 KB: a write(2) per ~150 rows, not per 10; not larger: inside User-Mode Linux a write
    // to the host file system holds the whole guest (its kernel is not preemptible) while it runs
    constexpr std::size_t kFileBuf = 1 << 16;
    file_buf_ = std::make_unique<char[]>(kFileBuf);
    std::setvbuf(f_, file_buf_.get(), _IOFBF, kFileBuf);
    const std::string h = telemetry_csv_header() + "\n";
    if (std::fputs(h.c_str(), f_) < 0) io_error_ = true;
    th_ = std::thread([this] { run(); });
}

std::size_t TelemetryWriter::drain() {
    fw::Record r;
    char buf[4096];
    std::size_t n = 0;
    while (ring_.pop(r)) {
        if (f_ != nullptr) {
            const std::size_t len = format_telemetry_row(r, buf, sizeof buf);
            if (std::fwrite(buf, 1, len, f_) != len) io_error_ = true;
        }
        if (tap_ != nullptr) {
            if (tap_->decimation > 0 && r.cycle % tap_->decimation == 0 && !tap_->decimated.push(r))
                tap_->decimated_dropped.fetch_add(1, std::memory_order_relaxed);
            const std::int64_t late_ns = std::llround(r.lateness * 1e9);
            lateness_->add(late_ns);
            compute_->add(std::llround(r.compute_time * 1e9));
        }
        ++n;
    }
    if (tap_ != nullptr && n > 0) {
        tap_->latest.publish(r);  // the newest of this drain
        CycleStats st;
        st.records = lateness_->count();
        const auto us = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-3; };
        st.lateness_p50_us = us(lateness_->percentile_ns(0.5));
        st.lateness_p99_us = us(lateness_->percentile_ns(0.99));
        st.lateness_max_us = us(lateness_->max_ns());
        st.compute_p50_us = us(compute_->percentile_ns(0.5));
        st.compute_p99_us = us(compute_->percentile_ns(0.99));
        st.compute_max_us = us(compute_->max_ns());
        tap_->stats.publish(st);
    }
    written_ += f_ != nullptr ? n : 0;
    return n;
}

void TelemetryWriter::run() {
    // Wakes every 20 ms while the loop is real-time (20 records at 1 kHz; the ring holds 32768),
    // not once per record: each wake-up is a system call and a context switch next to the cycle,
    // which costs ~100 us inside User-Mode Linux. A lock-step run fills the ring faster than that:
    // while there is a backlog the writer keeps draining without sleeping.
    constexpr std::size_t kBacklog = fw::kTelemetryRingCapacity / 8;
    while (!stop_.load(std::memory_order_acquire)) {
        if (drain() < kBacklog) {
            linux_clock::sleep_for_ns(tap_ != nullptr ? std::min<std::int64_t>(tap_->poll_ns, 20'000'000)
                                                      : 20'000'000);  // 20 ms
        }
    }
    drain();
}

void TelemetryWriter::stop() {
    stop_.store(true, std::memory_order_release);
    if (th_.joinable()) th_.join();
    if (f_ != nullptr) {
        if (std::fclose(f_) != 0) io_error_ = true;
        f_ = nullptr;
    }
}

}  // namespace ddmr::host
