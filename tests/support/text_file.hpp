// text_file.hpp — what tests read back from a run: a whole file, and the number after a label in
// a run's printed summary.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace ddmr::test {

// The file's bytes ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The number right after `key` in `text` (-1 when the key is absent).
inline double number_after(const std::string& text, const std::string& key) {
    const auto at = text.find(key);
    if (at == std::string::npos) return -1;
    return std::stod(text.substr(at + key.size()));
}

}  // namespace ddmr::test
