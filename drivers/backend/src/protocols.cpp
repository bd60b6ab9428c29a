// The protocol table: one line per protocol (ddmr/drivers/protocol.hpp). Each name is a
// namespace that defines `extern const drivers::ProtocolDescriptor kProtocol` (in its folder
// drivers/<name>/, header ddmr/<name>/descriptor.hpp) and whose library adds itself to the
// DDMR_PROTOCOL_LIBRARIES property (drivers/<name>/CMakeLists.txt).
#define DDMR_PROTOCOL_TABLE(X) \
    X(odrive)                  \
    X(cia402)

#include <string>
#include <vector>

#include "ddmr/drivers/protocol.hpp"

#define DDMR_DECLARE_PROTOCOL(ns)                       \
    namespace ddmr::ns {                                \
    extern const drivers::ProtocolDescriptor kProtocol; \
    }
DDMR_PROTOCOL_TABLE(DDMR_DECLARE_PROTOCOL)
#undef DDMR_DECLARE_PROTOCOL

namespace ddmr::drivers {

namespace {

#define DDMR_TABLE_ENTRY(ns) &ddmr::ns::kProtocol,
const ProtocolDescriptor* const kBuiltIn[] = {DDMR_PROTOCOL_TABLE(DDMR_TABLE_ENTRY)};
#undef DDMR_TABLE_ENTRY

std::vector<const ProtocolDescriptor*>& registered() {
    static std::vector<const ProtocolDescriptor*> r;
    return r;
}

}  // namespace

const ProtocolDescriptor* find_protocol(const std::string& name) noexcept {
    for (const ProtocolDescriptor* d : kBuiltIn)
        if (name == d->name) return d;
    for (const ProtocolDescriptor* d : registered())
        if (name == d->name) return d;
    return nullptr;
}

std::vector<std::string> protocol_names() {
    std::vector<std::string> n;
    for (const ProtocolDescriptor* d : kBuiltIn) n.emplace_back(d->name);
    for (const ProtocolDescriptor* d : registered()) n.emplace_back(d->name);
    return n;
}

std::string protocol_list() {
    std::string l;
    for (const std::string& n : protocol_names()) l += (l.empty() ? "" : ", ") + n;
    return l;
}

const ProtocolDescriptor& protocol_of(const CanBackendConfig& cfg) {
    const ProtocolDescriptor* d = find_protocol(cfg.protocol);
    if (d == nullptr)
        throw CanBackendError(cfg.interface + ": unknown protocol '" + cfg.protocol + "' (known: " + protocol_list() +
                              ")");
    return *d;
}

void register_protocol(const ProtocolDescriptor& d) {
    if (d.name == nullptr || d.name[0] == '\0') throw CanBackendError("register_protocol: a protocol needs a name");
    if (find_protocol(d.name) != nullptr)
        throw CanBackendError(std::string("register_protocol: protocol ") + d.name + " is already known");
    registered().push_back(&d);
}

}  // namespace ddmr::drivers
