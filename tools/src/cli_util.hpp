#pragma once
// Command-line wiring shared by the subcommands (no library logic here).

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace gridwalk::tools {

/// Subcommands register the function that runs them; it returns the exit code.
using CommandFn = std::function<int()>;
void set_command(CLI::App* sub, CommandFn fn);
/// The command of the parsed subcommand chain, or nullptr.
const CommandFn* selected_command(const CLI::App& app);

/// Parses "a:b" into two numbers. @throws InputError naming `option` and `text`.
void parse_pair(const std::string& option, const std::string& text, double* a, double* b);

/// Prints JSON to stdout, indented.
void print_json(const nlohmann::json& j);

/// Median of a list of numbers (the list is reordered).
double median(std::vector<double> values);

}  // namespace gridwalk::tools

namespace gridwalk::tools {
/// Registers stereo, stereo-eval, bench stereo and demo.
void add_stereo_commands(CLI::App& app);
}  // namespace gridwalk::tools
