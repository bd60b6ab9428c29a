#include "ddmr/tools/yaml_reader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace ddmr::tools {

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

double YamlMap::number(const std::string& key, double def, Range r) {
    YAML::Node nn;
    if (!find(key, nn)) return def;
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

double YamlMap::number_required(const std::string& key, Range r) {
    if (!has(key)) {
        used_.insert(key);
        fail(key, ": missing (a number " + r.describe() + " is required)");
    }
    return number(key, 0.0, r);
}

long long YamlMap::integer(const std::string& key, long long def, long long lo, long long hi) {
    YAML::Node nn;
    if (!find(key, nn)) return def;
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
    YAML::Node nn;
    if (!find(key, nn)) return def;
    const YAML::Node* n = &nn;
    const std::string s = n->IsScalar() ? n->Scalar() : scalar_text(*n);
    if (s == "true") return true;
    if (s == "false") return false;
    fail(key, " = '" + s + "': must be true or false");
}

std::string YamlMap::string(const std::string& key, const std::string& def) {
    YAML::Node nn;
    if (!find(key, nn)) return def;
    const YAML::Node* n = &nn;
    if (!n->IsScalar()) fail(key, " = " + scalar_text(*n) + ": must be a string");
    return n->Scalar();
}

std::string YamlMap::choice(const std::string& key, const std::string& def, const std::vector<std::string>& allowed) {
    const std::string v = string(key, def);
    for (const auto& a : allowed)
        if (a == v) return v;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(key, " = '" + v + "': must be one of " + list);
}

std::vector<double> YamlMap::numbers(const std::string& key, const std::vector<double>& def, std::size_t n, Range r) {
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
    const bool present = find(key, nn);
    return YamlMap(present ? nn : YAML::Node(), file_, key_path(key));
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
    if (!in) throw ConfigError(file + ": cannot open the configuration file");
    try {
        return YAML::Load(in);
    } catch (const YAML::Exception& e) {
        throw ConfigError(file + ": not valid YAML: line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
    }
}

}  // namespace ddmr::tools
