#include "gridwalk/report/gnuplot.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::report {
namespace fs = std::filesystem;

std::string gnuplot_program() {
  if (const char* env = std::getenv("GRIDWALK_GNUPLOT"); env && *env)
    return ::access(env, X_OK) == 0 ? std::string(env) : std::string();
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (fs::path(dir.empty() ? "." : dir) / "gnuplot").string();
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

namespace {

// Runs gnuplot on a script file in `dir`; returns its exit status and what it printed.
int run_gnuplot(const std::string& program, const std::string& script_path, const std::string& dir,
                const std::string& log_path) {
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    if (!std::freopen(log_path.c_str(), "w", stderr)) ::_exit(126);
    if (!std::freopen("/dev/null", "w", stdout)) ::_exit(126);
    ::execl(program.c_str(), program.c_str(), script_path.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

void plot(const std::string& script, const std::string& stem, int width, int height,
          const std::string& data_dir) {
  if (width < 64 || height < 64 || width > 8192 || height > 8192)
    throw InputError("plot " + stem + ": size " + std::to_string(width) + " x " +
                     std::to_string(height) + " (64 to 8192 pixels a side)");
  const std::string program = gnuplot_program();
  if (program.empty())
    throw InputError("gnuplot not found (PATH or GRIDWALK_GNUPLOT): the figure " + stem +
                     " needs it; install it with: apt-get install gnuplot-nox");
  const fs::path out = fs::absolute(stem);
  const std::string tmp_png = out.string() + ".png.tmp", tmp_svg = out.string() + ".svg.tmp";
  const std::string script_path = out.string() + ".gp", log_path = out.string() + ".gp.log";
  std::ostringstream full;
  full << "set encoding utf8\n"
       << "set terminal pngcairo size " << width << "," << height
       << " font 'DejaVu Sans,11' noenhanced\n"
       << "set output " << quoted(tmp_png) << "\n"
       << script << "\n"
       << "set terminal svg size " << width << "," << height
       << " dynamic font 'DejaVu Sans,11' noenhanced\n"
       << "set output " << quoted(tmp_svg) << "\n"
       << "replot\n"
       << "unset output\n";
  // The script stays beside the figure, so that it can be edited and drawn again.
  write_bytes_atomically(script_path, full.str());
  const int status = run_gnuplot(program, script_path, fs::absolute(data_dir).string(), log_path);
  std::string log;
  {
    std::ifstream in(log_path);
    std::ostringstream s;
    s << in.rdbuf();
    log = s.str();
  }
  std::error_code ec;
  fs::remove(log_path, ec);
  const bool made = fs::is_regular_file(tmp_png, ec) && fs::file_size(tmp_png, ec) > 0 &&
                    fs::is_regular_file(tmp_svg, ec) && fs::file_size(tmp_svg, ec) > 0;
  if (status != 0 || !made) {
    fs::remove(tmp_png, ec);
    fs::remove(tmp_svg, ec);
    while (!log.empty() && (log.back() == '\n' || log.back() == ' ')) log.pop_back();
    throw InputError("gnuplot failed on " + script_path + " (exit " + std::to_string(status) + ")" +
                     (log.empty() ? std::string() : ": " + log));
  }
  fs::rename(tmp_png, out.string() + ".png");
  fs::rename(tmp_svg, out.string() + ".svg");
}

}  // namespace gridwalk::report
