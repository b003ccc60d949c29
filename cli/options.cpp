#include "options.hpp"

#include <fmt/format.h>

#include <charconv>

namespace cmkf::cli {

CLI::Validator whole_number_in(std::uint64_t lo, std::uint64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& v) -> std::string {
        std::uint64_t x = 0;
        const char* end = v.data() + v.size();
        const auto [ptr, ec] = std::from_chars(v.data(), end, x);
        if (v.empty() || ec == std::errc::invalid_argument || ptr != end)
          return fmt::format("\"{}\" is not a whole number (digits only)", v);
        if (ec == std::errc::result_out_of_range || x < lo || x > hi)
          return fmt::format("{} is not in [{}, {}]", v, lo, hi);
        return {};
      },
      fmt::format("INT in [{}, {}]", lo, hi));
}

void add_scenario_options(CLI::App* sub, std::string& scenario, std::vector<std::string>& sets) {
  sub->add_option("--scenario", scenario, "\"seed\" (built-in) or a scenario TOML file")
      ->capture_default_str();
  sub->add_option("--set", sets,
                  "Override a key: KEY=VALUE with a TOML value, e.g. "
                  "--set truth.S_v=[2e-6,1e-6]");
}
void add_requirements_option(CLI::App* sub, std::string& requirements) {
  sub->add_option("--requirements", requirements,
                  "\"builtin\" (verification/requirements.toml) or a requirements TOML file")
      ->capture_default_str();
}
void add_out_option(CLI::App* sub, std::string& out) {
  sub->add_option("--out", out, "Output directory")->required();
}

}  // namespace cmkf::cli
