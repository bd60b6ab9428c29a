#include "alloc_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__)
#define DDMR_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DDMR_ASAN 1
#endif
#endif

namespace {
std::atomic<std::uint64_t> g_total{0};
thread_local std::uint64_t t_count = 0;  // constant-initialised, no TLS allocation
thread_local std::atomic<std::uint64_t>* t_mirror = nullptr;
std::atomic<bool> g_active{false};

inline void count_one() noexcept {
    ++t_count;
    if (t_mirror != nullptr) t_mirror->fetch_add(1, std::memory_order_relaxed);
    g_total.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

namespace ddmr::test {
std::uint64_t allocations_this_thread() noexcept { return t_count; }
void mirror_this_thread(std::atomic<std::uint64_t>* mirror) noexcept { t_mirror = mirror; }
std::uint64_t allocations_total() noexcept { return g_total.load(std::memory_order_relaxed); }
bool alloc_counter_active() noexcept {
    // Probe: one malloc must move the counter. Called through volatile pointers so the
    // compiler cannot elide the pair (it may, for a plain malloc/free, at -O2).
    void* (*volatile do_malloc)(std::size_t) = &std::malloc;
    void (*volatile do_free)(void*) = &std::free;
    const std::uint64_t before = t_count;
    void* p = do_malloc(16);
    do_free(p);
    const bool moved = t_count != before;
    t_count = before;
    if (moved && t_mirror != nullptr) t_mirror->fetch_sub(1, std::memory_order_relaxed);  // the probe's own
    g_total.fetch_sub(moved ? 1 : 0, std::memory_order_relaxed);
    return moved && g_active.load();
}
}  // namespace ddmr::test

#ifdef DDMR_ASAN
extern "C" {
void __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                               void (*free_hook)(const volatile void*));
}
namespace {
void on_malloc(const volatile void*, std::size_t) { count_one(); }
void on_free(const volatile void*) {}
struct Installer {
    Installer() {
        __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
        g_active = true;
    }
} g_installer;
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
    count_one();
    return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
    count_one();
    return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
    count_one();
    return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(std::size_t al, std::size_t n) {
    count_one();
    return __libc_memalign(al, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) {
    count_one();
    return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
    count_one();
    void* p = __libc_memalign(al, n);
    if (p == nullptr) return 12;  // ENOMEM
    *out = p;
    return 0;
}
}
namespace {
struct Activate {
    Activate() { g_active = true; }
} g_activate;
}  // namespace
#endif
