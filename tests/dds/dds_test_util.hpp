// tests/dds/dds_test_util.hpp — what the DDS tests share: loopback settings on a domain of the
// test's own (ctest runs test processes in parallel: each test case has its own domain id, so
// that no two talk to each other), a sink that records what the node hands over, waiting with a
// deadline (no fixed sleeps).
#pragma once

#include <chrono>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "ddmr/dds/node.hpp"

namespace ddmr::test {

inline dds::Settings loopback(std::uint32_t domain) {
    dds::Settings s;
    s.enabled = true;
    s.domain_id = domain;
    s.interface = "lo";
    s.peers = "127.0.0.1";
    return s;
}

// Polls `done` until true or `timeout_s` passed; returns its last value.
inline bool wait_for(const std::function<bool()>& done, double timeout_s = 5.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!done()) {
        if (std::chrono::steady_clock::now() > end) return done();
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return true;
}

struct RecordingSink : dds::InputSink {
    mutable std::mutex m;
    std::vector<dds::VelocityCommand> velocities;
    std::vector<dds::PathInput> paths;
    std::vector<dds::OperatorInput> commands;
    struct Refused {
        dds::InputKind kind;
        dds::Refusal why;
        std::string text;
    };
    std::vector<Refused> refused;
    void on_velocity(const dds::VelocityCommand& c) override {
        const std::lock_guard<std::mutex> l(m);
        velocities.push_back(c);
    }
    void on_path(const dds::PathInput& p) override {
        const std::lock_guard<std::mutex> l(m);
        paths.push_back(p);
    }
    void on_command(const dds::OperatorInput& c) override {
        const std::lock_guard<std::mutex> l(m);
        commands.push_back(c);
    }
    void on_refused(dds::InputKind k, dds::Refusal r, const std::string& why) override {
        const std::lock_guard<std::mutex> l(m);
        refused.push_back({k, r, why});
    }
    std::size_t accepted() const {
        const std::lock_guard<std::mutex> l(m);
        return velocities.size() + paths.size() + commands.size();
    }
    std::size_t n_refused() const {
        const std::lock_guard<std::mutex> l(m);
        return refused.size();
    }
    template <class F>
    auto locked(F&& f) const {
        const std::lock_guard<std::mutex> l(m);
        return f();
    }
};

}  // namespace ddmr::test
