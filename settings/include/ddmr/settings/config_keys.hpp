// ddmr/settings/config_keys.hpp — the one table of configuration keys.
//
// Every key a `ddmr` YAML file may hold is one ConfigKey row: its full path, type, default,
// range or choices, unit and meaning. The rows are the single source of
//   - the parser's ranges and choices (host/src/app_config.cpp, can_config.cpp, and each CAN
//     protocol's parse through its ProtocolDescriptor::config_keys): YamlMap, given the table,
//     takes a key's range from its row, and refuses (std::logic_error, a programming error) to
//     read a key that has no row, with another type, range or choices than its row, or whose
//     default in the code differs from the row's;
//   - `ddmr config --list` (the table as text) and `ddmr config --list --markdown`, which
//     generates docs/config.md (the test `config_doc` diffs the two; regenerate with
//     `build/tools/ddmr config --list --markdown > docs/config.md`).
// tests/tools/config_keys_test.cpp checks that the parser reads exactly the table's keys.
//
// Adding a key: one row in settings/src/config_keys.cpp (a protocol's own keys: one row in its
// descriptor's table, e.g. drivers/odrive/src/descriptor.cpp), one read of it in the parser,
// then regenerate docs/config.md.
//
// Start-up only (allocates, throws); never used by the cycle.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ddmr/settings/yaml_reader.hpp"

namespace ddmr::settings {

enum class KeyType {
    number,    // a real number in `range`
    integer,   // an integer in [lo, hi]
    boolean,   // true | false
    string,    // any text
    choice,    // one of `choices`
    cpu_list,  // one integer in [lo, hi] or a list of them
    mapping,   // a section whose keys the table does not list (can: on a protocol without rows)
};

struct ConfigKey {
    std::string path;  // "loop.rate_hz"
    KeyType type = KeyType::number;
    // The default as YAML text ("1000", "true", "circle"), checked against the code's default when
    // the key is absent; text in parentheses describes a default that is not one value ("(derived
    // from m_c_kg ..., N2)", "(required)") and is not checked.
    std::string def;
    std::string def_can;               // the default on `backend: can` when it differs ("" = same as def)
    Range range{};                     // number
    long long lo = 0, hi = 0;          // integer, cpu_list
    std::vector<std::string> choices;  // choice
    std::string unit;                  // "s", "Nm/s", "" for none
    std::string meaning;
    std::string only;  // a condition on where the key applies ("protocol odrive"), "" = always
};

// Row builders: one line per key in the tables.
ConfigKey num_key(std::string path, std::string def, Range r, std::string unit, std::string meaning);
ConfigKey int_key(std::string path, std::string def, long long lo, long long hi, std::string unit, std::string meaning);
ConfigKey bool_key(std::string path, std::string def, std::string meaning);
ConfigKey str_key(std::string path, std::string def, std::string meaning);
ConfigKey choice_key(std::string path, std::string def, std::vector<std::string> choices, std::string meaning);

// A key table, indexed by path, and the context its defaults are checked in.
class KeyTable {
public:
    KeyTable() = default;
    explicit KeyTable(std::vector<ConfigKey> rows);
    void add(ConfigKey row);  // a duplicate path is a std::logic_error
    const ConfigKey* find(const std::string& path) const;
    const std::vector<ConfigKey>& rows() const { return rows_; }

    // Parse-time context: the backend whose defaults apply.
    mutable bool can_backend = false;
    // Every path the parser read (the test compares it with the rows).
    mutable std::set<std::string> read;

private:
    std::vector<ConfigKey> rows_;
    std::map<std::string, std::size_t> index_;
};

// The tables themselves live with what they configure: the application's keys in
// host/app_config.hpp (app_key_table), the `can:` section's in drivers/can_config.hpp
// (can_key_table: the common keys and every registered protocol's own).

// `ddmr config --list`: the table as aligned text; `markdown`: docs/config.md.
std::string format_key_table(const KeyTable& t, bool markdown);
// The default of a row as shown ("1000", "sim: false, can: true").
std::string default_text(const ConfigKey& k);
// The range or choices of a row as shown ("> 0", "in [1, 20000]", "circle | eight").
std::string range_text(const ConfigKey& k);

}  // namespace ddmr::settings
