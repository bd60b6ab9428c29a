// ddmr/settings/yaml_reader.hpp — strict, validating access to a YAML mapping.
//
// Configuration is parsed once at start-up into plain structs. Every key is checked for type
// and range, and a key nobody asked for is an error: YamlMap records which keys were read and
// finish() rejects the rest. Every error is a ConfigError whose message names the file, the
// full key path, the offending value and what is allowed, e.g.
//   config/paper.yaml: robot.m_c = -70: must be > 0
// Start-up only (allocates, throws); never used by the cycle.
#pragma once

#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace ddmr::settings {

class KeyTable;
struct ConfigKey;
enum class KeyType;

class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A closed or open numeric interval. Defaults to the whole real line.
struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false;
    bool hi_open = false;

    static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
    static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
    static Range closed(double a, double b) { return {a, b, false, false}; }
    static Range open(double a, double b) { return {a, b, true, true}; }
    static Range at_least(double a) { return {a, std::numeric_limits<double>::infinity(), false, false}; }

    bool contains(double v) const;
    bool operator==(const Range&) const = default;
    std::string describe() const;  // "> 0", "in (0, 1)", "in [1, 100]", ...
};

class YamlMap {
public:
    // `node` must be a mapping or null (an absent section reads as empty).
    YamlMap(const YAML::Node& node, std::string file, std::string path);

    // Checks every read against the key table (config_keys.hpp) from now on, and hands it to the
    // sub-mappings made after: a key without a row, or read as another type, with another range
    // or choices, or with a default other than the row's, is a std::logic_error (a programming
    // error, not bad input). A range or choices left out below are then the row's. nullptr: off.
    void use_keys(const KeyTable* table) { keys_ = table; }
    const KeyTable* keys() const { return keys_; }

    bool has(const std::string& key) const;

    // No range given: the key table's (without one: any finite number).
    double number(const std::string& key, double def, std::optional<Range> r = std::nullopt);
    double number_required(const std::string& key, std::optional<Range> r = std::nullopt);
    long long integer(const std::string& key, long long def, long long lo, long long hi);
    long long integer(const std::string& key, long long def);  // [lo, hi] of the key table
    bool boolean(const std::string& key, bool def);
    std::string string(const std::string& key, const std::string& def);
    // One of `allowed` (left out: the key table's choices); the error lists them.
    std::string choice(const std::string& key, const std::string& def, const std::vector<std::string>& allowed);
    std::string choice(const std::string& key, const std::string& def);
    // A sequence of exactly `n` numbers, each in r.
    std::vector<double> numbers(const std::string& key, const std::vector<double>& def, std::size_t n, Range r = {});
    // A sub-mapping (empty if absent). Its own finish() must be called.
    YamlMap map(const std::string& key);

    // Throws ConfigError naming the first key that was never read.
    void finish() const;

    const std::string& file() const { return file_; }
    std::string key_path(const std::string& key) const;
    [[noreturn]] void fail(const std::string& key, const std::string& what) const;

private:
    // Marks `key` as read; true and the value in `out` if present.
    bool find(const std::string& key, YAML::Node& out);
    // The key table's row of `key` (nullptr without a table), checked to be of type `t`.
    const ConfigKey* row(const std::string& key, KeyType t) const;
    // The row's default (for this backend) must be `def` (the code's), unless it is a description.
    void check_default(const ConfigKey* r, const std::string& def) const;
    void check_default(const ConfigKey* r, double def) const;
    std::string string_value(const std::string& key, const std::string& def);
    const KeyTable* keys_ = nullptr;
    YAML::Node node_;
    std::string file_;
    std::string path_;
    std::set<std::string> used_;
};

// Loads a YAML file; a missing or unparsable file is a ConfigError naming it (and the line).
YAML::Node load_yaml_file(const std::string& file);

}  // namespace ddmr::settings
