#include "ddmr/settings/yaml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <fstream>
#include <sstream>
#include "ddmr/settings/config_keys.hpp"

namespace ddmr::settings {

namespace {
std::string fmt_num(double v) {
    std::ostringstream o;
    o.precision(10);
    o << v;
    return o.str();
}
std::string scalar_text(const YAML::Node& n) {
    if (n.IsScalar()) return n.Scalar();
    if (n.IsSequence()) return "a list";
    if (n.IsMap()) return "a mapping";
    return "null";
}
}  // namespace

bool Range::contains(double v) const {
    if (std::isnan(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
}

std::string Range::describe() const {
    const bool lo_inf = std::isinf(lo);
    const bool hi_inf = std::isinf(hi);
    if (lo_inf && hi_inf) return "a finite number";
    if (hi_inf) return std::string(lo_open ? "> " : ">= ") + fmt_num(lo);
    if (lo_inf) return std::string(hi_open ? "< " : "<= ") + fmt_num(hi);
    return std::string("in ") + (lo_open ? "(" : "[") + fmt_num(lo) + ", " + fmt_num(hi) + (hi_open ? ")" : "]");
}

YamlMap::YamlMap(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
        throw ConfigError(file_ + ": " + (path_.empty() ? std::string("top level") : path_) +
                          ": must be a mapping of keys to values, got " + scalar_text(node_));
    }
}

std::string YamlMap::key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

void YamlMap::fail(const std::string& key, const std::string& what) const {
    throw ConfigError(file_ + ": " + key_path(key) + what);
}

const ConfigKey* YamlMap::row(const std::string& key, KeyType t) const {
    if (keys_ == nullptr) return nullptr;
    const std::string path = key_path(key);
    const ConfigKey* r = keys_->find(path);
    if (r == nullptr)
        throw std::logic_error("key table: the parser reads " + path + ", which has no row (host/src/app_keys.cpp)");
    const bool ok = r->type == t || (r->type == KeyType::cpu_list && (t == KeyType::integer || t == KeyType::number));
    if (!ok) throw std::logic_error("key table: " + path + " is read as another type than its row's");
    keys_->read.insert(path);
    return r;
}

void YamlMap::check_default(const ConfigKey* r, const std::string& def) const {
    if (r == nullptr) return;
    const std::string& want = keys_->can_backend && !r->def_can.empty() ? r->def_can : r->def;
    if (!want.empty() && want.front() == '(') return;  // a description, not one value
    if (want != def)
        throw std::logic_error("key table: " + r->path + " defaults to " + def + " in the code, " + want +
                               " in its row");
}

void YamlMap::check_default(const ConfigKey* r, double def) const {
    if (r == nullptr) return;
    const std::string& want = keys_->can_backend && !r->def_can.empty() ? r->def_can : r->def;
    if (!want.empty() && want.front() == '(') return;
    double w = 0.0;
    try {
        w = std::stod(want);
    } catch (const std::exception&) {
        throw std::logic_error("key table: " + r->path + ": default '" + want + "' is not a number");
    }
    if (!(std::fabs(w - def) <= 1e-12 * std::max(1.0, std::fabs(def))))
        throw std::logic_error("key table: " + r->path + " defaults to " + fmt_num(def) + " in the code, " + want +
                               " in its row");
}

bool YamlMap::has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined(); }

bool YamlMap::find(const std::string& key, YAML::Node& out) {
    used_.insert(key);
    if (!node_.IsMap()) return false;
    for (auto it = node_.begin(); it != node_.end(); ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == key) {
            out = it->second;  // a handle to the same node
            return true;
        }
    }
    return false;
}

double YamlMap::number(const std::string& key, double def, std::optional<Range> given) {
    const ConfigKey* rw = row(key, KeyType::number);
    if (rw != nullptr && rw->type == KeyType::number && given && !(*given == rw->range))
        throw std::logic_error("key table: " + rw->path + " is read with the range " + given->describe() +
                               ", its row says " + rw->range.describe());
    const Range r = rw != nullptr && rw->type == KeyType::number ? rw->range : given.value_or(Range{});
    YAML::Node nn;
    if (!find(key, nn)) {
        check_default(rw, def);
        return def;
    }
    const YAML::Node* n = &nn;
    if (!n->IsScalar()) fail(key, " = " + scalar_text(*n) + ": must be a number " + r.describe());
    double v = 0.0;
    const std::string& s = n->Scalar();
    try {
        std::size_t pos = 0;
        v = std::stod(s, &pos);
        if (pos != s.size()) throw std::invalid_argument(s);
    } catch (const std::exception&) {
        fail(key, " = '" + s + "': not a number (must be " + r.describe() + ")");
    }
    if (!std::isfinite(v) || !r.contains(v)) fail(key, " = " + s + ": must be " + r.describe());
    return v;
}

double YamlMap::number_required(const std::string& key, std::optional<Range> given) {
    const ConfigKey* rw = row(key, KeyType::number);
    const Range r = rw != nullptr ? rw->range : given.value_or(Range{});
    if (!has(key)) {
        used_.insert(key);
        fail(key, ": missing (a number " + r.describe() + " is required)");
    }
    return number(key, 0.0, given);
}

long long YamlMap::integer(const std::string& key, long long def) {
    const ConfigKey* rw = row(key, KeyType::integer);
    if (rw == nullptr)
        throw std::logic_error("key table: " + key_path(key) + " is read without a range and without a table");
    return integer(key, def, rw->lo, rw->hi);
}

long long YamlMap::integer(const std::string& key, long long def, long long lo, long long hi) {
    const ConfigKey* rw = row(key, KeyType::integer);
    if (rw != nullptr && (rw->lo != lo || rw->hi != hi))
        throw std::logic_error("key table: " + rw->path + " is read with another range than its row's");
    YAML::Node nn;
    if (!find(key, nn)) {
        check_default(rw, std::to_string(def));
        return def;
    }
    const YAML::Node* n = &nn;
    const std::string range = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!n->IsScalar()) fail(key, " = " + scalar_text(*n) + ": must be " + range);
    const std::string& s = n->Scalar();
    long long v = 0;
    try {
        std::size_t pos = 0;
        v = std::stoll(s, &pos, 0);
        if (pos != s.size()) throw std::invalid_argument(s);
    } catch (const std::exception&) {
        fail(key, " = '" + s + "': must be " + range);
    }
    if (v < lo || v > hi) fail(key, " = " + s + ": must be " + range);
    return v;
}

bool YamlMap::boolean(const std::string& key, bool def) {
    const ConfigKey* rw = row(key, KeyType::boolean);
    YAML::Node nn;
    if (!find(key, nn)) {
        check_default(rw, def ? "true" : "false");
        return def;
    }
    const YAML::Node* n = &nn;
    const std::string s = n->IsScalar() ? n->Scalar() : scalar_text(*n);
    if (s == "true") return true;
    if (s == "false") return false;
    fail(key, " = '" + s + "': must be true or false");
}

std::string YamlMap::string(const std::string& key, const std::string& def) {
    const ConfigKey* rw = row(key, KeyType::string);
    if (!has(key)) check_default(rw, def);
    return string_value(key, def);
}

std::string YamlMap::string_value(const std::string& key, const std::string& def) {
    YAML::Node nn;
    if (!find(key, nn)) return def;
    const YAML::Node* n = &nn;
    if (!n->IsScalar()) fail(key, " = " + scalar_text(*n) + ": must be a string");
    return n->Scalar();
}

std::string YamlMap::choice(const std::string& key, const std::string& def) {
    const ConfigKey* rw = row(key, KeyType::choice);
    if (rw == nullptr)
        throw std::logic_error("key table: " + key_path(key) + " is read without choices and without a table");
    return choice(key, def, rw->choices);
}

std::string YamlMap::choice(const std::string& key, const std::string& def, const std::vector<std::string>& allowed) {
    const ConfigKey* rw = row(key, KeyType::choice);
    if (rw != nullptr && rw->choices != allowed)
        throw std::logic_error("key table: " + rw->path + " is read with other choices than its row's");
    if (!has(key)) check_default(rw, def);
    const std::string v = string_value(key, def);
    for (const auto& a : allowed)
        if (a == v) return v;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(key, " = '" + v + "': must be one of " + list);
}

std::vector<double> YamlMap::numbers(const std::string& key, const std::vector<double>& def, std::size_t n, Range r) {
    const ConfigKey* rw = row(key, KeyType::number);
    if (rw != nullptr && rw->type == KeyType::cpu_list &&
        !(r == Range::closed(static_cast<double>(rw->lo), static_cast<double>(rw->hi))))
        throw std::logic_error("key table: " + rw->path + " is read with another range than its row's");
    YAML::Node nn;
    if (!find(key, nn)) return def;
    const YAML::Node* node = &nn;
    if (!node->IsSequence() || node->size() != n)
        fail(key, " = " + scalar_text(*node) + ": must be a list of " + std::to_string(n) + " numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < n; ++i) {
        const YAML::Node& e = (*node)[i];
        double v = 0.0;
        bool ok = e.IsScalar();
        if (ok) {
            try {
                std::size_t pos = 0;
                v = std::stod(e.Scalar(), &pos);
                ok = pos == e.Scalar().size();
            } catch (const std::exception&) {
                ok = false;
            }
        }
        if (!ok || !std::isfinite(v) || !r.contains(v))
            fail(key, "[" + std::to_string(i) + "] = " + scalar_text(e) + ": must be a number " + r.describe());
        out.push_back(v);
    }
    return out;
}

YamlMap YamlMap::map(const std::string& key) {
    YAML::Node nn;
    if (keys_ != nullptr) {  // a section needs no row; one that has a row (can:) is then read
        if (const ConfigKey* r = keys_->find(key_path(key))) keys_->read.insert(r->path);
    }
    const bool present = find(key, nn);
    YamlMap m(present ? nn : YAML::Node(), file_, key_path(key));
    m.keys_ = keys_;
    return m;
}

void YamlMap::finish() const {
    if (!node_.IsMap()) return;
    for (auto it = node_.begin(); it != node_.end(); ++it) {
        const std::string k = it->first.IsScalar() ? it->first.Scalar() : "?";
        if (used_.count(k) == 0) throw ConfigError(file_ + ": " + key_path(k) + ": unknown key");
    }
}

YAML::Node load_yaml_file(const std::string& file) {
    std::ifstream in(file);
    if (!in) throw ConfigError(file + ": cannot open the configuration file: " + std::strerror(errno));
    try {
        return YAML::Load(in);
    } catch (const YAML::Exception& e) {
        throw ConfigError(file + ": not valid YAML: line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
    }
}

}  // namespace ddmr::settings
