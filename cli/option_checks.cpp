#include "commands.hpp"

#include <charconv>
#include <cmath>

namespace splitprint::cli {

namespace {

// CLI11's PositiveNumber and NonNegativeNumber print the whole double range in their messages
// ("Value 0 not in range 0.000000 to 17976931348623157…"); these say what is wrong.
CLI::Validator number_check(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        double value = 0.0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        const bool in_range = zero_allowed ? value >= 0.0 : value > 0.0;
        if (ec == std::errc() && end == text.data() + text.size() && in_range && std::isfinite(value)) return {};
        return std::string(zero_allowed ? "must be zero or a positive number" : "must be a positive number") +
               ", not '" + text + "'";
      },
      zero_allowed ? "NONNEGATIVE" : "POSITIVE");
}

}  // namespace

const CLI::Validator& positive_number() {
  static const CLI::Validator check = number_check(false);
  return check;
}

const CLI::Validator& non_negative_number() {
  static const CLI::Validator check = number_check(true);
  return check;
}

}  // namespace splitprint::cli
