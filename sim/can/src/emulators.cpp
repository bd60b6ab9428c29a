// The sim side's protocol table: one line per protocol, naming make_<protocol>_emulator
// (defined in src/<protocol>_emulator.cpp, declared here from the table; the built-in ones also in
// ddmr/sim/can_emulators.hpp for the tests that build one directly).
#define DDMR_EMULATOR_TABLE(X) \
    X(odrive)                  \
    X(cia402)

#include <stdexcept>
#include <string>
#include <vector>

#include "ddmr/sim/can_emulators.hpp"

namespace ddmr::sim {

#define DDMR_EMULATOR_DECLARATION(name) \
    std::unique_ptr<DriveEmulator> make_##name##_emulator(const drivers::CanBackendConfig& cfg);
DDMR_EMULATOR_TABLE(DDMR_EMULATOR_DECLARATION)
#undef DDMR_EMULATOR_DECLARATION

namespace {

#define DDMR_EMULATOR_ENTRY(name) EmulatorDescriptor{#name, make_##name##_emulator},
const EmulatorDescriptor kBuiltIn[] = {DDMR_EMULATOR_TABLE(DDMR_EMULATOR_ENTRY)};
#undef DDMR_EMULATOR_ENTRY

std::vector<const EmulatorDescriptor*>& registered() {
    static std::vector<const EmulatorDescriptor*> r;
    return r;
}

const EmulatorDescriptor* find(const std::string& name) noexcept {
    for (const EmulatorDescriptor& d : kBuiltIn)
        if (name == d.protocol) return &d;
    for (const EmulatorDescriptor* d : registered())
        if (name == d->protocol) return d;
    return nullptr;
}

}  // namespace

std::unique_ptr<DriveEmulator> make_drive_emulator(const drivers::CanBackendConfig& cfg) {
    if (const EmulatorDescriptor* d = find(cfg.protocol)) return d->make(cfg);
    std::string known;
    for (const EmulatorDescriptor& d : kBuiltIn) known += (known.empty() ? "" : ", ") + std::string(d.protocol);
    for (const EmulatorDescriptor* d : registered()) known += (known.empty() ? "" : ", ") + std::string(d->protocol);
    throw std::invalid_argument("protocol " + cfg.protocol +
                                " has no simulated drives (sim/can/src/emulators.cpp has " + known + ")");
}

std::vector<std::string> emulator_names() {
    std::vector<std::string> v;
    for (const EmulatorDescriptor& d : kBuiltIn) v.emplace_back(d.protocol);
    for (const EmulatorDescriptor* d : registered()) v.emplace_back(d->protocol);
    return v;
}

void register_emulator(const EmulatorDescriptor& d) {
    if (find(d.protocol) != nullptr)
        throw std::invalid_argument(std::string("register_emulator: protocol ") + d.protocol + " already has one");
    registered().push_back(&d);
}

}  // namespace ddmr::sim
