#include "cli_util.hpp"

#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>

#include "gridwalk/core/error.hpp"
#include "gridwalk/core/stderr_capture.hpp"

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

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Progress::Progress(std::string what, std::size_t total)
    : what_(std::move(what)), total_(total), start_s_(now_s()) {}

void Progress::update(std::size_t done, const std::string& detail) {
  const double t = now_s();
  if (t - last_s_ < 0.5 && done < total_) return;
  last_s_ = t;
  const double elapsed = t - start_s_;
  const std::lock_guard<std::recursive_mutex> lock(stderr_mutex());
  std::cerr << what_ << ": " << done << "/" << total_;
  if (done > 0 && done < total_) {
    const double left = elapsed / done * (total_ - done);
    std::cerr << ", " << static_cast<int>(elapsed + 0.5) << " s so far, about "
              << static_cast<int>(left + 0.5) << " s left";
  }
  if (!detail.empty()) std::cerr << " (" << detail << ")";
  std::cerr << std::endl;
}

void Progress::finish() {
  const std::lock_guard<std::recursive_mutex> lock(stderr_mutex());
  std::cerr << what_ << ": done in " << format_number(std::round((now_s() - start_s_) * 10) / 10)
            << " s" << std::endl;
}

namespace {
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int sig) {
  if (g_interrupted) {  // the second one: now
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_interrupted = 1;
}
}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}

bool interrupted() { return g_interrupted != 0; }

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace gridwalk::tools
