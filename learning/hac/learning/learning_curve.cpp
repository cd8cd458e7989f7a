#include "hac/learning/learning_curve.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string_view>
#include <system_error>
#include <vector>

extern char** environ;

namespace hac::learning {
namespace {

void put_number(std::string& line, double value) {
  if (std::isnan(value)) return;  // empty cell
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  if (ec == std::errc{}) line.append(text, end);
}

std::string_view phase_name(TrainingPhase phase) {
  return phase == TrainingPhase::mba ? "mba" : "ppo";
}

/// gnuplot single-quoted string: no escapes, a quote is doubled.
std::string gnuplot_string(std::string_view text) {
  std::string out = "'";
  for (char ch : text) {
    out += ch;
    if (ch == '\'') out += '\'';
  }
  out += '\'';
  return out;
}

std::optional<std::string> find_program(const std::string& program) {
  if (program.empty()) return std::nullopt;
  if (program.find('/') != std::string::npos) {
    if (::access(program.c_str(), X_OK) == 0) return program;
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  std::string_view dirs = path != nullptr ? path : "/usr/bin:/bin";
  while (true) {
    const std::size_t colon = dirs.find(':');
    std::string candidate(dirs.substr(0, colon));
    if (candidate.empty()) candidate = ".";
    candidate.push_back('/');
    candidate.append(program);  // (not dir + "/" + program: GCC 12 -Wrestrict false positive)
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    if (colon == std::string_view::npos) break;
    dirs.remove_prefix(colon + 1);
  }
  return std::nullopt;
}

std::string last_line_of(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::string last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;  // gnuplot's last stderr line is the error itself
  }
  return last;
}

}  // namespace

std::expected<void, Error> write_learning_curve(const std::filesystem::path& csv_path,
                                                const std::filesystem::path& png_path,
                                                std::span<const LearningCurveRow> rows,
                                                const LearningCurveOptions& options) {
  {
    std::ofstream csv(csv_path, std::ios::trunc);
    if (!csv) {
      return std::unexpected(Error{ErrorCode::io_error, csv_path.string() + ": cannot create (" +
                                                            std::strerror(errno) + ")"});
    }
    csv << "iteration,phase,mean_reward,best_reward,policy_loss,value_loss,entropy,approx_kl,"
           "clip_fraction\n";
    std::string line;
    for (const LearningCurveRow& row : rows) {
      line = std::to_string(row.iteration);
      line += ',';
      line += phase_name(row.phase);
      for (double v : {row.mean_reward, row.best_reward, row.policy_loss, row.value_loss,
                       row.entropy, row.approx_kl, row.clip_fraction}) {
        line += ',';
        put_number(line, v);
      }
      line += '\n';
      csv << line;
    }
    csv.flush();
    if (!csv)
      return std::unexpected(Error{ErrorCode::io_error, csv_path.string() + ": write failed"});
  }
  if (png_path.empty()) return {};

  const std::optional<std::string> gnuplot = find_program(options.gnuplot);
  if (!gnuplot) {
    return std::unexpected(
        Error{ErrorCode::gnuplot_not_found, "gnuplot not found ('" + options.gnuplot +
                                                "', install gnuplot-nox); " + csv_path.string() +
                                                " written, " + png_path.string() + " skipped"});
  }
  bool has_mba = false;
  bool has_ppo = false;
  for (const auto& row : rows) {
    const bool plottable = !std::isnan(row.mean_reward) || !std::isnan(row.best_reward);
    (row.phase == TrainingPhase::mba ? has_mba : has_ppo) |= plottable;
  }
  if (!has_mba && !has_ppo) {
    return std::unexpected(Error{ErrorCode::invalid_argument,
                                 "learning curve: no rewards to plot; " + csv_path.string() +
                                     " written, " + png_path.string() + " skipped"});
  }

  std::filesystem::path script = png_path;
  script += ".gp";
  std::filesystem::path log = png_path;
  log += ".log";
  {
    std::ofstream gp(script, std::ios::trunc);
    if (!gp) {
      return std::unexpected(Error{ErrorCode::io_error, script.string() + ": cannot create"});
    }
    const std::string data = gnuplot_string(csv_path.string());
    gp << "set terminal pngcairo size 1000,600 font 'sans,10'\n"
       << "set output " << gnuplot_string(png_path.string()) << "\n"
       << "set datafile separator comma\n"
       << "set title " << gnuplot_string(options.title) << " noenhanced\n"
       << "set xlabel 'iteration'\nset ylabel 'reward (Eq. 7)'\nset grid\nset key bottom right\n";
    std::vector<std::string> series;
    if (has_mba) {
      series.push_back(data +
                       " skip 1 using 1:(strcol(2) eq 'mba' ? column(3) : NaN)"
                       " with linespoints pt 7 ps 0.5 lc rgb '#1f77b4' title 'MBA mean score'");
      series.push_back(data +
                       " skip 1 using 1:(strcol(2) eq 'mba' ? column(4) : NaN)"
                       " with lines dt 2 lc rgb '#1f77b4' title 'MBA best score'");
    }
    if (has_ppo) {
      series.push_back(data +
                       " skip 1 using 1:(strcol(2) eq 'ppo' ? column(3) : NaN)"
                       " with linespoints pt 7 ps 0.5 lc rgb '#d62728' title 'PPO mean reward'");
    }
    gp << "plot ";
    for (std::size_t i = 0; i < series.size(); ++i) gp << (i > 0 ? ", \\\n     " : "") << series[i];
    gp << "\n";
    if (!gp.flush())
      return std::unexpected(Error{ErrorCode::io_error, script.string() + ": write failed"});
  }

  std::error_code stale;
  std::filesystem::remove(png_path, stale);  // success is judged by the PNG's presence
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::string program = *gnuplot;
  std::string script_arg = script.string();
  std::vector<char*> argv = {program.data(), script_arg.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  if (spawned == 0) {
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  const std::string complaint = spawned == 0 ? last_line_of(log) : std::strerror(spawned);
  std::error_code ignored;
  std::filesystem::remove(script, ignored);
  std::filesystem::remove(log, ignored);
  const bool exited_ok = spawned == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!exited_ok || !std::filesystem::exists(png_path, ignored)) {
    std::string what = spawned != 0 ? "could not start"
                                    : "exited with status " + std::to_string(WEXITSTATUS(status));
    return std::unexpected(
        Error{ErrorCode::gnuplot_failed,
              *gnuplot + " " + what + (complaint.empty() ? "" : ": " + complaint) + "; " +
                  csv_path.string() + " written, " + png_path.string() + " not produced"});
  }
  return {};
}

}  // namespace hac::learning
