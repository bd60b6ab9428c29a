#include "ddmr/host/realtime.hpp"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace ddmr::host {

namespace {

class LinuxRtSystem final : public RtSystem {
public:
    int set_fifo_priority(int priority) override {
        sched_param sp{};
        sp.sched_priority = priority;
        return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    }
    int set_other_policy() override {
        sched_param sp{};
        sp.sched_priority = 0;
        return pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
    }
    int set_affinity(const std::vector<int>& cpus) override {
        cpu_set_t set;
        CPU_ZERO(&set);
        for (int c : cpus) {
            if (c < 0 || c >= CPU_SETSIZE) return EINVAL;
            CPU_SET(c, &set);
        }
        return pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    }
    int lock_memory() override { return mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno; }
    int unlock_memory() override { return munlockall() == 0 ? 0 : errno; }
    int max_fifo_priority() override { return sched_get_priority_max(SCHED_FIFO); }
    long rtprio_limit() override { return limit(RLIMIT_RTPRIO, 1); }
    long memlock_limit_kb() override { return limit(RLIMIT_MEMLOCK, 1024); }
    std::string online_cpus() override {
        std::ifstream f("/sys/devices/system/cpu/online");
        std::string s;
        if (f && std::getline(f, s) && !s.empty()) return s;
        const long n = sysconf(_SC_NPROCESSORS_ONLN);
        return n > 1 ? "0-" + std::to_string(n - 1) : "0";
    }
    bool preempt_rt() override {
        std::ifstream f("/sys/kernel/realtime");
        int v = 0;
        if (f >> v && v == 1) return true;
        utsname u{};
        return uname(&u) == 0 && std::strstr(u.version, "PREEMPT_RT") != nullptr;
    }
    std::string kernel_release() override {
        utsname u{};
        return uname(&u) == 0 ? std::string(u.release) : std::string("?");
    }

private:
    static long limit(int resource, long unit) {
        rlimit r{};
        if (getrlimit(resource, &r) != 0) return 0;
        if (r.rlim_cur == RLIM_INFINITY) return -1;
        return static_cast<long>(r.rlim_cur / static_cast<rlim_t>(unit));
    }
};

std::string errno_text(int e) {
    return std::string(strerrordesc_np(e) ? strerrordesc_np(e) : "unknown error") + " (" +
           (strerrorname_np(e) ? strerrorname_np(e) : "?") + ")";
}

std::string limit_text(long v, const char* unit) { return v < 0 ? std::string("unlimited") : std::to_string(v) + unit; }

std::string cpu_list(const std::vector<int>& cpus) {
    std::string s;
    for (std::size_t i = 0; i < cpus.size(); ++i) s += (i ? "," : "") + std::to_string(cpus[i]);
    return s;
}

RtSettingReport fifo_report(const RealtimeConfig& cfg, RtSystem& sys, int rc) {
    RtSettingReport r{"sched_fifo_priority", RtStatus::not_requested, "SCHED_OTHER"};
    if (cfg.sched_fifo_priority <= 0) return r;
    const int p = cfg.sched_fifo_priority;
    if (rc == 0) {
        r.status = RtStatus::applied;
        r.detail = "SCHED_FIFO " + std::to_string(p) + " (cycle thread only)";
        return r;
    }
    r.status = RtStatus::refused;
    r.detail = "SCHED_FIFO " + std::to_string(p) + " refused: " + errno_text(rc);
    if (rc == EPERM)
        r.detail += "; needs CAP_SYS_NICE or RLIMIT_RTPRIO >= " + std::to_string(p) + " (now " +
                    limit_text(sys.rtprio_limit(), "") +
                    "): run as root, setcap cap_sys_nice+ep, or 'rtprio' in limits.conf";
    else if (rc == EINVAL) r.detail += "; priority must be 1.." + std::to_string(sys.max_fifo_priority());
    r.detail += "; running at SCHED_OTHER";
    return r;
}

RtSettingReport affinity_report(const RealtimeConfig& cfg, RtSystem& sys, int rc) {
    RtSettingReport r{"cpu_affinity", RtStatus::not_requested, "any CPU (" + sys.online_cpus() + ")"};
    if (cfg.cpu_affinity.empty()) return r;
    if (rc == 0) {
        r.status = RtStatus::applied;
        r.detail = "CPU " + cpu_list(cfg.cpu_affinity) + " (cycle thread only; online " + sys.online_cpus() + ")";
        return r;
    }
    r.status = RtStatus::refused;
    r.detail = "CPU " + cpu_list(cfg.cpu_affinity) + " refused: " + errno_text(rc);
    if (rc == EINVAL) r.detail += "; online CPUs are " + sys.online_cpus();
    else if (rc == EPERM) r.detail += "; the CPU set is restricted (cgroup cpuset)";
    r.detail += "; running on any CPU";
    return r;
}

RtSettingReport mlock_report(const RealtimeConfig& cfg, RtSystem& sys, int rc) {
    RtSettingReport r{"mlockall", RtStatus::not_requested, "memory may be paged"};
    if (!cfg.mlockall) return r;
    if (rc == 0) {
        r.status = RtStatus::applied;
        r.detail = "mlockall(MCL_CURRENT | MCL_FUTURE)";
        return r;
    }
    r.status = RtStatus::refused;
    r.detail = "mlockall(MCL_CURRENT | MCL_FUTURE) refused: " + errno_text(rc);
    if (rc == EPERM || rc == ENOMEM)
        r.detail += "; needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK (now " +
                    limit_text(sys.memlock_limit_kb(), " KiB") +
                    "): run as root, setcap cap_ipc_lock+ep, or 'memlock unlimited' in limits.conf";
    r.detail += "; memory may be paged";
    return r;
}

}  // namespace

RtSystem& linux_rt_system() {
    static LinuxRtSystem sys;
    return sys;
}

const char* to_string(RtStatus s) {
    switch (s) {
        case RtStatus::not_requested: return "not requested";
        case RtStatus::applied: return "applied";
        case RtStatus::refused: return "NOT PERMITTED";
    }
    return "?";
}

bool RealtimeReport::any_refused() const {
    for (const RtSettingReport& s : settings)
        if (s.status == RtStatus::refused) return true;
    return false;
}

std::string RealtimeReport::format(const std::string& indent) const {
    std::ostringstream o;
    for (const RtSettingReport& s : settings) {
        o << indent << "real-time " << s.name;
        for (std::size_t i = s.name.size(); i < 20; ++i) o << ' ';
        o << to_string(s.status) << ": " << s.detail << "\n";
    }
    o << indent << "real-time kernel          " << kernel
      << (preempt_rt ? " (PREEMPT_RT)" : " (not PREEMPT_RT: wake-up latency has no hard bound)") << "\n";
    return o.str();
}

std::string RealtimeReport::refusals() const {
    std::string s;
    for (const RtSettingReport& r : settings)
        if (r.status == RtStatus::refused) s += (s.empty() ? "" : "; ") + r.name + ": " + r.detail;
    return s;
}

// noinline: the alloca'd block lies below the caller's frame, i.e. where the loop's frames go.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) noexcept {
    if (bytes == 0) return;
    auto* p = static_cast<volatile unsigned char*>(alloca(bytes));
    const long page = sysconf(_SC_PAGESIZE) > 0 ? sysconf(_SC_PAGESIZE) : 4096;
    for (std::size_t i = 0; i < bytes; i += static_cast<std::size_t>(page)) p[i] = 0;
    p[bytes - 1] = 0;
}

namespace {
struct ThreadArgs {
    const RealtimeConfig* cfg;
    RtSystem* sys;
    const std::function<void()>* body;
    const std::function<void(const RealtimeReport&)>* on_report;
    CycleThreadResult* res;
    int mlock_rc;
    std::size_t stack_bytes;
};

void* cycle_thread_main(void* arg) {
    auto& a = *static_cast<ThreadArgs*>(arg);
    const RealtimeConfig& cfg = *a.cfg;
    RtSystem& sys = *a.sys;
    RealtimeReport& rep = a.res->report;
    try {
        const int aff_rc = cfg.cpu_affinity.empty() ? 0 : sys.set_affinity(cfg.cpu_affinity);
        const int fifo_rc = cfg.sched_fifo_priority > 0 ? sys.set_fifo_priority(cfg.sched_fifo_priority) : 0;
        rep.settings.push_back(fifo_report(cfg, sys, fifo_rc));
        rep.settings.push_back(affinity_report(cfg, sys, aff_rc));
        rep.settings.push_back(mlock_report(cfg, sys, a.mlock_rc));
        RtSettingReport pf{"prefault_stack_kb", RtStatus::not_requested, "stack pages fault in on first use"};
        const std::size_t want = static_cast<std::size_t>(cfg.prefault_stack_kb > 0 ? cfg.prefault_stack_kb : 0) * 1024;
        if (want > 0) {
            prefault_stack(want);
            pf.status = RtStatus::applied;
            pf.detail = std::to_string(cfg.prefault_stack_kb) + " KiB of the cycle thread's " +
                        std::to_string(a.stack_bytes / 1024) + " KiB stack touched" +
                        (a.mlock_rc == 0 && cfg.mlockall ? " and locked" : "");
        }
        rep.settings.push_back(pf);
        rep.kernel = sys.kernel_release();
        rep.preempt_rt = sys.preempt_rt();
        rep.memory_locked = cfg.mlockall && a.mlock_rc == 0;
        if (*a.on_report) (*a.on_report)(rep);
        if (cfg.required && rep.any_refused()) {
            a.res->error = "realtime.required is true and a setting was refused: " + rep.refusals();
        } else {
            (*a.body)();
            a.res->ran = true;
        }
        if (fifo_rc == 0 && cfg.sched_fifo_priority > 0) sys.set_other_policy();  // before the thread ends
    } catch (const std::exception& e) {
        a.res->error = e.what();
    } catch (...) {
        a.res->error = "unknown exception on the cycle thread";
    }
    return nullptr;
}
}  // namespace

CycleThreadResult run_on_cycle_thread(const RealtimeConfig& cfg, RtSystem& sys, const std::function<void()>& body,
                                      const std::function<void(const RealtimeReport&)>& on_report) {
    CycleThreadResult res;
    const int mlock_rc = cfg.mlockall ? sys.lock_memory() : 0;
    const std::size_t prefault = static_cast<std::size_t>(cfg.prefault_stack_kb > 0 ? cfg.prefault_stack_kb : 0) * 1024;
    std::size_t stack = std::size_t{8} << 20;
    if (prefault + (std::size_t{1} << 20) > stack) stack = prefault + (std::size_t{1} << 20);
    ThreadArgs args{&cfg, &sys, &body, &on_report, &res, mlock_rc, stack};

    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, stack);
    pthread_t th{};
    const int rc = pthread_create(&th, &attr, &cycle_thread_main, &args);
    pthread_attr_destroy(&attr);
    if (rc != 0) {
        res.error = "cannot start the cycle thread: " + errno_text(rc);
    } else {
        pthread_join(th, nullptr);
    }
    if (cfg.mlockall && mlock_rc == 0) sys.unlock_memory();
    return res;
}

}  // namespace ddmr::host
