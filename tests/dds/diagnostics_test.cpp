// The diagnostics topic carries the real figures (docs/ros2.md, "diagnostics"): `ddmr run` with
// dds.enabled in-process, a Cyclone DDS reader of rt/diagnostics on loopback (domain 211), and a
// backend of the test's own around the simulated robot whose read() (on the cycle's thread) makes
// the figures known in advance:
//  - bus counters: rx_ignored = reads / 100, tx_dropped = reads / 250 (the read count is the clock);
//  - overruns: read() stalls 4 ms at reads 500 and 1500: the executive counts >= 2 overruns;
//  - allocations: read() allocates 3 times at read 2500: before it the diagnostics say 0, after it
//    exactly 3 (and the run's own count agrees: nothing else on the cycle's thread allocated).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "ddmr/dds/messages.hpp"
#include "ddmr/dds/participant.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/host/dds_producer.hpp"
#include "ddmr/host/runner.hpp"
#include "ddmr/sim/sim_drives.hpp"
#include "dds_test_util.hpp"

using namespace ddmr;

namespace {

constexpr std::uint32_t kStall1 = 500, kStall2 = 1500, kAllocAt = 2500, kAllocs = 3;

// The simulated robot behind counters a CAN backend would have.
class CountingBackend final : public hal::WheelDrives {
public:
    explicit CountingBackend(const host::AppConfig& cfg) : robot_(cfg.plant, cfg.sensors), inner_(robot_) {}
    hal::StartResult start() override { return inner_.start(); }
    hal::LinkStatus read(std::int64_t now_ns, hal::DriveFeedback& out) noexcept override {
        const std::uint32_t n = ++reads_;
        if (n == kStall1 || n == kStall2) std::this_thread::sleep_for(std::chrono::milliseconds(4));
        if (n == kAllocAt)
            for (std::uint32_t i = 0; i < kAllocs; ++i) {
                void* volatile p = std::malloc(64);  // through volatile: the pair cannot be elided
                std::free(p);
            }
        hal::LinkStatus l = inner_.read(now_ns, out);
        l.rx_ignored = n / 100;
        l.tx_dropped = n / 250;
        return l;
    }
    void write(std::int64_t now_ns, const hal::TorqueCommand& cmd) noexcept override { inner_.write(now_ns, cmd); }
    hal::StopResult stop() noexcept override { return inner_.stop(); }

private:
    sim::SimRobot robot_;
    sim::SimWheelDrives inner_;
    std::uint32_t reads_ = 0;
};

using Values = std::map<std::string, std::string>;
struct Diag {
    std::map<std::string, Values> status;  // by status name
};

}  // namespace

TEST(DdsDiagnostics, CarryTheBackendsBusCountersTheExecutivesOverrunsAndTheCycleThreadsAllocations) {
    ASSERT_TRUE(test::alloc_counter_active());
    const std::filesystem::path out = std::filesystem::temp_directory_path() / "ddmr_dds_diagnostics";
    std::filesystem::remove_all(out);
    host::AppConfig cfg = host::load_app_config(std::string(DDMR_SOURCE_DIR) + "/config/live-dds.yaml");
    cfg.dds.domain_id = 211;
    cfg.dds.diagnostics_rate_hz = 5.0;
    cfg.duration_s = 4.0;
    cfg.out_dir = out.string();
    cfg.telemetry = false;
    cfg.live.start_disarmed = false;  // the loop starts at once (the robot stays at rest: no command)
    cfg.overrun_budget = -1;          // the stalls must not trip it
    cfg.backend = "can";              // made by the hook below
    std::unique_ptr<host::LiveProducer> producer = host::make_dds_producer(cfg);
    host::RunHooks hooks;
    hooks.live_producer = producer.get();
    hooks.allocations_this_thread = &test::allocations_this_thread;
    hooks.mirror_allocations = &test::mirror_this_thread;
    hooks.make_can_backend = [](const host::AppConfig& c) { return std::make_unique<CountingBackend>(c); };

    // The reader first (reliable, keep last 1: a reader that keeps up sees every message).
    const dds::Settings s = test::loopback(cfg.dds.domain_id);
    dds::Entity pp = dds::create_participant(s);
    dds::Entity topic = dds::create_topic(pp.get(), &diagnostic_msgs_msg_dds__DiagnosticArray__desc, s, "diagnostics");
    dds::Entity reader = dds::create_reader(pp.get(), topic.get(), dds::Profile::diagnostics);

    host::RunResult res;
    std::string error;
    std::atomic<bool> done{false};
    std::thread runner([&] {
        try {
            res = host::run(cfg, hooks);
        } catch (const std::exception& e) {
            error = e.what();
        }
        done = true;
    });
    std::vector<Diag> got;
    while (!done.load()) {
        void* buf[1] = {nullptr};
        dds_sample_info_t info[1];
        const int n = dds_take(reader.get(), buf, info, 1, 1);
        if (n <= 0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
            continue;
        }
        if (info[0].valid_data) {
            const auto& a = *static_cast<const diagnostic_msgs_msg_dds__DiagnosticArray_*>(buf[0]);
            Diag d;
            for (std::uint32_t i = 0; i < a.status._length; ++i) {
                const auto& st = a.status._buffer[i];
                Values& v = d.status[st.name];
                for (std::uint32_t k = 0; k < st.values._length; ++k)
                    v[st.values._buffer[k].key] = st.values._buffer[k].value;
            }
            got.push_back(std::move(d));
        }
        dds_return_loan(reader.get(), buf, n);
    }
    runner.join();
    ASSERT_EQ(error, "");
    EXPECT_TRUE(res.allocations_counted);
    EXPECT_EQ(res.cycle_allocations, kAllocs) << "the run's own count: the test backend's allocations and nothing else";
    EXPECT_GE(res.exec.overruns, 2u);

    std::size_t before = 0, after = 0, with_bus = 0;
    std::uint64_t last_overruns = 0;
    for (const Diag& d : got) {
        if (d.status.count("ddmr: bus") == 0) continue;  // before the first cycle's record
        ++with_bus;
        const Values& bus = d.status.at("ddmr: bus");
        const Values& cyc = d.status.at("ddmr: cycle");
        const std::uint64_t rx = std::stoull(bus.at("rx_ignored")), tx = std::stoull(bus.at("tx_dropped"));
        // one read count n behind both: rx = n / 100, tx = n / 250
        EXPECT_GE(tx, rx * 100 / 250);
        EXPECT_LE(tx, (rx * 100 + 99) / 250);
        EXPECT_EQ(bus.at("link_down"), "0");
        EXPECT_EQ(bus.at("bus_off"), "0");
        const std::uint64_t ov = std::stoull(cyc.at("overruns"));
        if (rx * 100 > kStall2) {  // both stalls lie behind this record
            EXPECT_GE(ov, 2u) << "rx_ignored " << rx;
        }
        EXPECT_LE(ov, res.exec.overruns);
        EXPECT_GE(ov, last_overruns) << "the count only grows";
        last_overruns = ov;
        // The record is at most a few writer periods (20 ms) older than the allocation figure read
        // with it: 100 reads (100 ms) of margin either side of the allocating read.
        if ((rx + 1) * 100 < kAllocAt) {
            EXPECT_EQ(cyc.at("allocations"), "0") << "rx_ignored " << rx;
            ++before;
        }
        if (rx * 100 >= kAllocAt) {
            EXPECT_EQ(cyc.at("allocations"), std::to_string(kAllocs)) << "rx_ignored " << rx;
            ++after;
        }
    }
    EXPECT_GE(before, 2u) << "diagnostics messages before the allocating read";
    EXPECT_GE(after, 2u) << "diagnostics messages after it";
    std::printf(
        "[ figures  ] %zu diagnostics messages (%zu with the cycle's record), %zu before the allocations, %zu after; "
        "overruns: last message %llu, the run %llu\n",
        got.size(), with_bus, before, after, static_cast<unsigned long long>(last_overruns),
        static_cast<unsigned long long>(res.exec.overruns));
}
