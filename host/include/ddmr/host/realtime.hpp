// ddmr/host/realtime.hpp — the real-time settings of the cycle thread (Linux side).
//
// The configuration's `realtime:` section asks for up to four things; each is applied at
// start-up and reported once, as applied, refused (with the errno text and what would permit
// it) or not requested:
//   sched_fifo_priority  SCHED_FIFO at this priority (1..99) for the cycle thread only;
//   cpu_affinity         the CPUs the cycle thread may run on;
//   mlockall             mlockall(MCL_CURRENT | MCL_FUTURE) for the process (no page-outs);
//   prefault_stack_kb    touch this much of the cycle thread's stack before the first cycle,
//                        so the loop never takes a page fault on its stack.
// A refusal (no CAP_SYS_NICE / RLIMIT_RTPRIO, no CAP_IPC_LOCK / RLIMIT_MEMLOCK, a CPU that is
// not there) is said once and the run goes on without it, unless `required: true`: then it is
// a start-up error (exit code 1) and no cycle runs. The kernel's kind (PREEMPT_RT or not) is
// reported alongside: on a kernel without PREEMPT_RT SCHED_FIFO is granted but the wake-up
// latency has no hard bound.
//
// The cycle thread is its own thread (run_on_cycle_thread): the telemetry writer and every
// other thread keep SCHED_OTHER and their own CPUs. The system calls go through RtSystem so
// that a test can refuse them (EPERM, EINVAL, ENOMEM) without privileges. Start-up code only:
// allocates, never called by the cycle.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace ddmr::host {

struct RealtimeConfig {
    int sched_fifo_priority = 0;    // 1..99 = SCHED_FIFO at that priority; 0 = not requested (SCHED_OTHER)
    std::vector<int> cpu_affinity;  // CPU numbers; empty = not requested
    bool mlockall = false;
    int prefault_stack_kb = 0;  // [KiB] 0 = not requested
    bool required = false;      // a refused setting is a start-up error

    bool any() const { return sched_fifo_priority > 0 || !cpu_affinity.empty() || mlockall || prefault_stack_kb > 0; }
};

// The operating-system calls behind the settings. Each returns 0 or an errno value. The thread
// calls act on the calling thread.
class RtSystem {
public:
    virtual ~RtSystem() = default;
    virtual int set_fifo_priority(int priority) = 0;             // pthread_setschedparam(self, SCHED_FIFO)
    virtual int set_other_policy() = 0;                          // back to SCHED_OTHER (tests, restore)
    virtual int set_affinity(const std::vector<int>& cpus) = 0;  // pthread_setaffinity_np(self)
    virtual int lock_memory() = 0;                               // mlockall(MCL_CURRENT | MCL_FUTURE)
    virtual int unlock_memory() = 0;                             // munlockall()
    virtual int max_fifo_priority() = 0;                         // sched_get_priority_max(SCHED_FIFO)
    virtual long rtprio_limit() = 0;                             // RLIMIT_RTPRIO soft limit (-1 = unlimited)
    virtual long memlock_limit_kb() = 0;                         // RLIMIT_MEMLOCK soft limit [KiB] (-1 = unlimited)
    virtual std::string online_cpus() = 0;                       // e.g. "0-1"
    virtual bool preempt_rt() = 0;                               // /sys/kernel/realtime = 1 or uname -v says PREEMPT_RT
    virtual std::string kernel_release() = 0;                    // uname -r
};
// The real system calls.
RtSystem& linux_rt_system();

enum class RtStatus { not_requested, applied, refused };
const char* to_string(RtStatus s);

struct RtSettingReport {
    std::string name;  // "sched_fifo_priority", "cpu_affinity", "mlockall", "prefault_stack_kb"
    RtStatus status = RtStatus::not_requested;
    std::string detail;  // what was applied, or why it was refused and what would permit it
};

struct RealtimeReport {
    std::vector<RtSettingReport> settings;  // the four, in the order above
    std::string kernel;                     // uname -r
    bool preempt_rt = false;
    bool memory_locked = false;  // mlockall succeeded (undone by the thread's end)

    bool any_refused() const;
    // "  real-time    sched_fifo_priority 80: applied (SCHED_FIFO 80)" …, one line each, plus the kernel.
    std::string format(const std::string& indent = "  ") const;
    // One line naming every refused setting and why ("" when none).
    std::string refusals() const;
};

// Touches `bytes` of the calling thread's stack (below this frame), page by page.
void prefault_stack(std::size_t bytes) noexcept;

struct CycleThreadResult {
    RealtimeReport report;
    bool ran = false;   // body ran (false: a required setting was refused, or no thread)
    std::string error;  // why it did not run
};

// Runs `body` on a new thread — the cycle thread — and waits for it: mlockall first (process
// wide), then on the new thread the CPU affinity, SCHED_FIFO and the pre-faulted stack, then
// body(). The thread's stack is at least 8 MiB and at least prefault + 1 MiB. When cfg.required
// and any setting was refused, body does not run (result.ran = false, error says why). After
// body the memory is unlocked again (a later run in the same process starts clean).
// `on_report` (optional) is called once, before body, with the report (e.g. to print refusals).
CycleThreadResult run_on_cycle_thread(const RealtimeConfig& cfg, RtSystem& sys, const std::function<void()>& body,
                                      const std::function<void(const RealtimeReport&)>& on_report = {});

}  // namespace ddmr::host
