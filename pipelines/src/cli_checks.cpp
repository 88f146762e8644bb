#include "cli_checks.hpp"

#include <cctype>
#include <string>

namespace raygrasp::cli {

CLI::Validator countIn(std::uint64_t lo, std::uint64_t hi) {
  const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const std::string expected = "expected a whole number in " + range + ", found '" + text + "'";
        std::size_t i = (!text.empty() && text[0] == '+') ? 1 : 0;
        if (i >= text.size() || text.size() - i > 20) return expected;
        std::uint64_t v = 0;
        for (; i < text.size(); ++i) {
          const unsigned char c = static_cast<unsigned char>(text[i]);
          if (!std::isdigit(c)) return expected;
          const std::uint64_t d = c - '0';
          if (v > (UINT64_MAX - d) / 10) return expected;  // overflow
          v = v * 10 + d;
        }
        if (v < lo || v > hi) return expected;
        text = std::to_string(v);  // no '+' or leading zeros for CLI11's base-0 conversion
        return {};
      },
      "[" + range + "]", "COUNT");
}

CLI::Validator seedValue() { return countIn(0, 9007199254740991ULL); }

}  // namespace raygrasp::cli
