// telemetry_csv.hpp — a run's telemetry.csv read back by column name (the unit in brackets left
// off: "v_traj[m/s]" is "v_traj"), for tests that judge a run from its record. A name the header
// does not have throws (std::out_of_range): a moved or renamed column fails the test, never reads
// another one.
#pragma once

#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ddmr::test {

struct Telemetry {
    std::map<std::string, std::size_t> col;
    std::vector<std::vector<double>> rows;
    double at(std::size_t row, const std::string& name) const { return rows.at(row).at(col.at(name)); }
    bool has(const std::string& name) const { return col.count(name) != 0; }
};

inline Telemetry load_telemetry(const std::string& file) {
    Telemetry t;
    std::ifstream f(file);
    if (!f) throw std::runtime_error(file + ": cannot be read");
    std::string line;
    std::getline(f, line);
    std::stringstream hs(line);
    std::size_t i = 0;
    for (std::string c; std::getline(hs, c, ',');) t.col[c.substr(0, c.find('['))] = i++;
    while (std::getline(f, line)) {
        std::vector<double> v;
        std::stringstream ls(line);
        for (std::string c; std::getline(ls, c, ',');) v.push_back(std::stod(c));
        if (v.size() != i)
            throw std::runtime_error(file + ": a row of " + std::to_string(v.size()) + " cells, the header has " +
                                     std::to_string(i));
        t.rows.push_back(std::move(v));
    }
    return t;
}

}  // namespace ddmr::test
