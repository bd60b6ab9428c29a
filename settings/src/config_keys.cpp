// The key table's rows, index and text forms (ddmr/settings/config_keys.hpp).
#include "ddmr/settings/config_keys.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace ddmr::settings {

ConfigKey num_key(std::string path, std::string def, Range r, std::string unit, std::string meaning) {
    ConfigKey k;
    k.path = std::move(path);
    k.type = KeyType::number;
    k.def = std::move(def);
    k.range = r;
    k.unit = std::move(unit);
    k.meaning = std::move(meaning);
    return k;
}

ConfigKey int_key(std::string path, std::string def, long long lo, long long hi, std::string unit,
                  std::string meaning) {
    ConfigKey k;
    k.path = std::move(path);
    k.type = KeyType::integer;
    k.def = std::move(def);
    k.lo = lo;
    k.hi = hi;
    k.unit = std::move(unit);
    k.meaning = std::move(meaning);
    return k;
}

ConfigKey bool_key(std::string path, std::string def, std::string meaning) {
    ConfigKey k;
    k.path = std::move(path);
    k.type = KeyType::boolean;
    k.def = std::move(def);
    k.meaning = std::move(meaning);
    return k;
}

ConfigKey str_key(std::string path, std::string def, std::string meaning) {
    ConfigKey k;
    k.path = std::move(path);
    k.type = KeyType::string;
    k.def = std::move(def);
    k.meaning = std::move(meaning);
    return k;
}

ConfigKey choice_key(std::string path, std::string def, std::vector<std::string> choices, std::string meaning) {
    ConfigKey k;
    k.path = std::move(path);
    k.type = KeyType::choice;
    k.def = std::move(def);
    k.choices = std::move(choices);
    k.meaning = std::move(meaning);
    return k;
}

KeyTable::KeyTable(std::vector<ConfigKey> rows) {
    for (ConfigKey& r : rows) add(std::move(r));
}

void KeyTable::add(ConfigKey row) {
    if (index_.count(row.path) != 0) throw std::logic_error("key table: " + row.path + " has two rows");
    index_.emplace(row.path, rows_.size());
    rows_.push_back(std::move(row));
}

const ConfigKey* KeyTable::find(const std::string& path) const {
    const auto it = index_.find(path);
    return it == index_.end() ? nullptr : &rows_[it->second];
}

namespace {

const char* type_name(KeyType t) {
    switch (t) {
        case KeyType::number: return "number";
        case KeyType::integer: return "integer";
        case KeyType::boolean: return "bool";
        case KeyType::string: return "string";
        case KeyType::choice: return "choice";
        case KeyType::cpu_list: return "int | list";
        case KeyType::mapping: return "mapping";
    }
    return "?";
}

std::string joined(const std::vector<std::string>& v, const char* sep) {
    std::string s;
    for (const std::string& e : v) s += (s.empty() ? "" : sep) + e;
    return s;
}

// Markdown cells: a '|' inside a cell is escaped.
std::string cell(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '|') o += "\\|";
        else o += c;
    }
    return o;
}

// Display width: UTF-8 continuation bytes take no column.
std::size_t width(const std::string& s) {
    std::size_t n = 0;
    for (unsigned char c : s) n += (c & 0xC0) != 0x80 ? 1 : 0;
    return n;
}

}  // namespace

std::string default_text(const ConfigKey& k) {
    std::string d = k.def;
    if (k.type == KeyType::string && d.empty()) d = "\"\"";
    if (k.def_can.empty()) return d;
    return "sim: " + d + ", can: " + k.def_can;
}

std::string range_text(const ConfigKey& k) {
    switch (k.type) {
        case KeyType::number: return k.range.describe();
        case KeyType::integer:
        case KeyType::cpu_list: return "[" + std::to_string(k.lo) + ", " + std::to_string(k.hi) + "]";
        case KeyType::choice: return joined(k.choices, " | ");
        case KeyType::boolean: return "true | false";
        case KeyType::string:
        case KeyType::mapping: return "";
    }
    return "";
}

std::string format_key_table(const KeyTable& t, bool markdown) {
    std::string o;
    if (markdown) {
        o += "# Configuration keys\n\n"
             "Every key a `ddmr` YAML configuration may hold (`config/paper.yaml` is the paper scenario, the\n"
             "`config/*-can0.yaml` and `*-vcan.yaml` files the CAN ones). A key that is absent takes its\n"
             "default; an unknown key, a value of the wrong type or out of range is refused at start-up with a\n"
             "message naming the key, the value and what is allowed (exit code 2, nothing runs). A file may\n"
             "start from another with `base: other.yaml`. The command line of `ddmr run` overrides some keys\n"
             "(`ddmr run --help`).\n\n"
             "Generated from the key table (host/src/app_keys.cpp, drivers/backend/src/can_config.cpp and each CAN\n"
             "protocol's descriptor), which is also what the parser checks against; do not edit by hand:\n\n"
             "    build/tools/ddmr config --list --markdown > docs/config.md\n\n"
             "(the test `config_doc` fails while this file differs from the table). Defaults that differ by\n"
             "backend are shown as `sim: …, can: …`; the CAN keys are described further in docs/can.md and\n"
             "docs/cia402.md.\n\n"
             "| key | type | default | range / choices | unit | meaning |\n"
             "|---|---|---|---|---|---|\n";
        for (const ConfigKey& k : t.rows()) {
            std::string meaning = k.meaning;
            if (!k.only.empty()) meaning = "(" + k.only + ") " + meaning;
            const std::string r = range_text(k);
            o += "| `" + k.path + "` | " + type_name(k.type) + " | " + cell(default_text(k)) + " | " +
                 (r.empty() ? "" : cell(r)) + " | " + cell(k.unit) + " | " + cell(meaning) + " |\n";
        }
        return o;
    }
    std::size_t wp = 3, wt = 4, wd = 7, wr = 5, wu = 4;
    for (const ConfigKey& k : t.rows()) {
        wp = std::max(wp, width(k.path));
        wt = std::max(wt, width(type_name(k.type)));
        wd = std::max(wd, width(default_text(k)));
        wr = std::max(wr, width(range_text(k)));
        wu = std::max(wu, width(k.unit));
    }
    const auto pad = [](std::string s, std::size_t w) {
        const std::size_t n = width(s);
        if (n < w) s.append(w - n, ' ');
        return s;
    };
    const auto line = [&](const std::string& p, const std::string& ty, const std::string& d, const std::string& r,
                          const std::string& u, const std::string& m) {
        std::string l =
            pad(p, wp) + "  " + pad(ty, wt) + "  " + pad(d, wd) + "  " + pad(r, wr) + "  " + pad(u, wu) + "  " + m;
        while (!l.empty() && l.back() == ' ') l.pop_back();
        return l + "\n";
    };
    o += line("key", "type", "default", "range", "unit", "meaning");
    for (const ConfigKey& k : t.rows())
        o += line(k.path, type_name(k.type), default_text(k), range_text(k), k.unit,
                  k.only.empty() ? k.meaning : "(" + k.only + ") " + k.meaning);
    return o;
}

}  // namespace ddmr::settings
