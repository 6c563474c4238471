#include "cli_util.hpp"

#include <algorithm>
#include <iostream>
#include <map>
#include <sstream>

#include "gridwalk/core/error.hpp"

namespace gridwalk::tools {
namespace {
std::map<const CLI::App*, CommandFn>& registry() {
  static std::map<const CLI::App*, CommandFn> r;
  return r;
}
}  // namespace

void set_command(CLI::App* sub, CommandFn fn) { registry()[sub] = std::move(fn); }

const CommandFn* selected_command(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) {
    if (const CommandFn* deeper = selected_command(*sub)) return deeper;
    auto it = registry().find(sub);
    if (it != registry().end()) return &it->second;
  }
  return nullptr;
}

void parse_pair(const std::string& option, const std::string& text, double* a, double* b) {
  const auto colon = text.find(':');
  bool ok = colon != std::string::npos;
  if (ok) {
    std::istringstream sa(text.substr(0, colon)), sb(text.substr(colon + 1));
    std::string rest;
    ok = (sa >> *a) && !(sa >> rest) && (sb >> *b) && !(sb >> rest);
  }
  if (!ok) throw InputError(option + " = " + text + " (expected two numbers as a:b)");
}

void print_json(const nlohmann::json& j) { std::cout << j.dump(2) << std::endl; }

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace gridwalk::tools
