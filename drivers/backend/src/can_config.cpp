#include "ddmr/drivers/can_config.hpp"

#include "ddmr/settings/config_keys.hpp"

#include <string>
#include <vector>

namespace ddmr::drivers {

using namespace ddmr::settings;

namespace {

// Another protocol's keys are errors naming their owner and where this protocol's own keys are,
// both from the protocol table (one place per fact).
void reject_foreign_keys(YamlMap& m, const ProtocolDescriptor& p) {
    std::string own_keys;
    for (const char* k : p.keys) own_keys += (own_keys.empty() ? "can." : ", can.") + std::string(k);
    for (const std::string& name : drivers::protocol_names()) {
        const ProtocolDescriptor& other = *drivers::find_protocol(name);
        if (&other == &p) continue;
        for (const char* key : other.keys) {
            bool own = false;
            for (const char* k : p.keys) own = own || std::string(k) == key;
            if (own || !m.has(key)) continue;
            m.fail(key, std::string(": only used with protocol ") + other.name + " (protocol is " + p.name +
                            ", whose keys are " + own_keys + ")");
        }
    }
}

}  // namespace

KeyTable can_key_table() {
    KeyTable t;
    t.add(str_key("can.interface", "(required)", "the CAN interface, e.g. can0 or vcan0 (1 to 15 characters)"));
    t.add(choice_key("can.protocol", "(required)", drivers::protocol_names(),
                     "the drives' protocol: a name of the protocol table"));
    t.add(int_key("can.bitrate_bit_s", "1000000", 10'000, 1'000'000, "bit/s",
                  "set on a real link; the bus budget's bitrate on any"));
    t.add(bool_key("can.virtual", "false", "vcan/vxcan: no link configuration"));
    t.add(int_key("can.restart_ms", "100", 0, 60'000, "ms", "automatic restart after bus-off (0 = manual)"));
    t.add(num_key("can.max_bus_load", "0.7", Range{0.0, 1.0, true, false}, "",
                  "allowed share of the bitrate for the cyclic traffic"));
    t.add(num_key("can.stop_timeout_s", "0.5", Range{0.0, 10.0, true, false}, "s",
                  "stop(): retry refused frames and wait for the drives to confirm, at most this"));
    t.add(int_key("can.max_consecutive_tx_drops", "5", 1, 1000, "cycles",
                  "cycles in a row whose torque frames the bus refused before the driver trips (tx_dropped)"));
    for (const std::string& name : drivers::protocol_names()) {
        const ProtocolDescriptor& p = *drivers::find_protocol(name);
        if (p.config_keys == nullptr) continue;
        for (ConfigKey& k : p.config_keys()) {
            if (t.find(k.path) != nullptr) {  // a key two protocols share (none today): one row, both named
                continue;
            }
            t.add(std::move(k));
        }
    }
    return t;
}

CanBackendConfig parse_can_config(YamlMap& m) {
    // The table of the can: section's keys (the caller may give its own), built per call: the
    // protocol names are its can.protocol choices, and tests register protocols at run time.
    const KeyTable own = m.keys() == nullptr ? can_key_table() : KeyTable();
    const KeyTable* keys = m.keys() == nullptr ? &own : m.keys();
    m.use_keys(keys);
    struct Reset {  // `own` dies with this call; the caller's map must not keep it
        YamlMap& m;
        const KeyTable* before;
        ~Reset() { m.use_keys(before); }
    } reset{m, keys == &own ? nullptr : keys};
    CanBackendConfig c;
    if (!m.has("interface")) m.fail("interface", ": missing (the CAN interface name, e.g. can0 or vcan0, is required)");
    c.interface = m.string("interface", c.interface);
    if (c.interface.empty() || c.interface.size() > 15)
        m.fail("interface", " = '" + c.interface + "': must be an interface name of 1 to 15 characters");
    const std::vector<std::string> known = drivers::protocol_names();
    if (!m.has("protocol")) m.fail("protocol", ": missing (one of " + drivers::protocol_list() + " is required)");
    c.protocol = m.choice("protocol", known.front(), known);
    c.bitrate_bit_s = static_cast<std::uint32_t>(m.integer("bitrate_bit_s", c.bitrate_bit_s, 10'000, 1'000'000));
    c.is_virtual = m.boolean("virtual", c.is_virtual);
    c.restart_ms = static_cast<std::uint32_t>(m.integer("restart_ms", c.restart_ms, 0, 60'000));
    c.max_bus_load = m.number("max_bus_load", c.max_bus_load, Range{0.0, 1.0, true, false});
    c.stop_timeout_s = m.number("stop_timeout_s", c.stop_timeout_s, Range{0.0, 10.0, true, false});
    c.max_consecutive_tx_drops =
        static_cast<std::uint32_t>(m.integer("max_consecutive_tx_drops", c.max_consecutive_tx_drops, 1, 1000));

    const ProtocolDescriptor& p = *drivers::find_protocol(c.protocol);
    reject_foreign_keys(m, p);
    if (p.config_keys == nullptr) m.use_keys(nullptr);  // a protocol without rows reads its keys unchecked
    p.parse(m, c);
    m.use_keys(keys);
    m.finish();
    return c;
}

}  // namespace ddmr::drivers
