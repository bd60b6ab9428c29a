// m7_compare — the paper scenario on the emulated Cortex-M7 (boards/mps2-an500/) against the host.
//
//   m7_compare --qemu qemu-system-arm --elf build-m7/ddmr_m7.elf --config config/paper.yaml
//
// Runs the board image in QEMU (mps2-an500, semihosting, -icount shift=0), reads the exact figures
// it prints for each dynamic law (the IEEE bits of RMS / max distance error, torque total
// variation, peak torque; cycles, end state, fault reason, saturated cycles), runs the same
// configuration on the host with each law through host::run() — the function `ddmr run` calls,
// on the file `ddmr run` loads — and compares: exit 0 when every figure agrees within the
// tolerances below, 1 otherwise, 2 on bad input. Why these tolerances: docs/benchmarks.md,
// "The core on a Cortex-M7".
#include <sys/wait.h>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <string>

#include "ddmr/host/runner.hpp"

namespace {

using namespace ddmr;

// Relative tolerance of the four figures. The target computes the same operations in the same
// order (no FMA contraction: -ffp-contract=off; x86-64 has no FMA in its baseline), so the
// differences come from libm alone: newlib's sin, cos, atan2, pow, exp against glibc's, each
// within an ulp or so of the true value but not always the same ulp. The closed loop feeds them
// back, and the sliding-mode laws' sign() switching turns a last-bit difference near s = 0 into a
// different switching sequence, so the runs part at the level of the chattering; the figures,
// averages over 35 s, move by far less than their own spread between seeds. Measured: see
// docs/benchmarks.md. 1e-6 relative is far below any change of the scenario (a gain changed by one
// part in 10^4 moves them by more), far above the measured difference.
constexpr double kRelTol = 1e-6;

struct Target {
    std::map<std::string, std::string> kv;
};

bool parse_bits(const std::string& s, double& out) {
    if (s.rfind("0x", 0) != 0) return false;
    const std::uint64_t b = std::stoull(s.substr(2), nullptr, 16);
    std::memcpy(&out, &b, sizeof out);
    return true;
}

int usage() {
    std::fputs("usage: m7_compare --qemu QEMU --elf IMAGE --config FILE\n", stderr);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    std::string qemu, elf, config;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--qemu") qemu = argv[i + 1];
        else if (a == "--elf") elf = argv[i + 1];
        else if (a == "--config") config = argv[i + 1];
        else return usage();
    }
    if (qemu.empty() || elf.empty() || config.empty() || argc % 2 == 0) return usage();

    // --- the target ---
    const std::string cmd = qemu + " -M mps2-an500 -nographic -monitor none -serial none -semihosting " +
                            "-icount shift=0 -kernel '" + elf + "' 2>&1";
    std::printf("m7_compare: %s\n", cmd.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    FILE* p = popen(cmd.c_str(), "r");
    if (p == nullptr) {
        std::perror("m7_compare: popen");
        return 2;
    }
    std::map<std::string, Target> target;
    std::array<char, 1024> line{};
    double calib_expected = 0, calib_measured = 0;
    while (std::fgets(line.data(), line.size(), p) != nullptr) {
        std::fputs(line.data(), stdout);
        std::istringstream in(line.data());
        std::string word;
        in >> word;
        if (word == "calibration") {
            in >> calib_expected >> calib_measured;
        } else if (word == "exact") {
            std::string law, kv;
            in >> law;
            while (in >> kv) {
                const auto eq = kv.find('=');
                if (eq != std::string::npos) target[law].kv[kv.substr(0, eq)] = kv.substr(eq + 1);
            }
        }
    }
    const int status = pclose(p);
    const double qemu_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::printf("m7_compare: QEMU exited %d after %.1f s (host time)\n", rc, qemu_s);
    bool ok = rc == 0;
    if (!ok) std::printf("FAIL: the target run did not exit 0\n");
    // The instruction counter: the loop's known count within one SysTick count (40) plus 1 %.
    if (!(calib_expected > 0) || std::fabs(calib_measured - calib_expected) > 40 + 0.01 * calib_expected) {
        std::printf("FAIL: instruction counter check: %.0f instructions measured as %.0f\n", calib_expected,
                    calib_measured);
        ok = false;
    }

    // --- the host, law by law ---
    host::AppConfig base;
    try {
        base = host::load_app_config(config);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "m7_compare: %s\n", e.what());
        return 2;
    }
    std::printf("\n%-5s %-22s %-24s %-24s %-10s\n", "law", "figure", "host", "M7 (QEMU)", "rel. diff");
    for (const auto& entry : host::kDynamicLawNames) {
        const char* const name = entry.name;
        const fw::DynamicLaw law = entry.value;
        const auto it = target.find(name);
        if (it == target.end()) {
            std::printf("FAIL: the target printed no figures for %s\n", name);
            ok = false;
            continue;
        }
        const auto& kv = it->second.kv;
        host::AppConfig cfg = base;
        cfg.dynamic_law = law;
        cfg.telemetry = false;  // the figures are the cycle's own metrics, not the telemetry's
        const host::RunResult r = host::run(cfg);
        const fw::RunMetrics& m = r.metrics;
        const auto text = [&](const char* key) {
            const auto f = kv.find(key);
            return f == kv.end() ? std::string("(missing)") : f->second;
        };
        const auto same = [&](const char* what, const std::string& host, const char* key) {
            const bool eq = host == text(key);
            std::printf("%-5s %-22s %-24s %-24s %s\n", name, what, host.c_str(), text(key).c_str(),
                        eq ? "equal" : "DIFFERENT");
            ok = ok && eq;
        };
        const auto near = [&](const char* what, double host, const char* key) {
            double t = std::nan("");
            const bool parsed = parse_bits(text(key), t);
            const double rel = std::fabs(t - host) / std::max(std::fabs(host), 1e-300);
            const bool good = parsed && (t == host || rel <= kRelTol);
            std::printf("%-5s %-22s %-24.17g %-24.17g %.2e%s\n", name, what, host, t, t == host ? 0.0 : rel,
                        good ? "" : "  BEYOND 1e-6");
            ok = ok && good;
        };
        same("cycles", std::to_string(r.exec.cycles), "cycles");
        same("state", fw::to_string(r.state), "state");
        same("reason", fw::to_string(r.fault), "reason");
        same("saturated cycles", std::to_string(m.saturated_cycles), "saturated");
        near("RMS distance [m]", m.best_rms_distance(), "rms");
        near("max distance [m]", m.best_max_distance(), "max");
        near("torque TV [Nm/s]", m.tv_per_s(), "tv");
        near("peak torque [Nm]", m.peak_torque_nm, "peak");
    }
    std::printf("\nm7_compare: %s\n", ok ? "the target agrees with the host" : "FAILED");
    return ok ? 0 : 1;
}
