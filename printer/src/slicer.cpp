#include <splitprint/printer/slicer.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <spawn.h>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace splitprint::printer {
namespace {

class SlicerCategory : public std::error_category {
 public:
  const char* name() const noexcept override { return "splitprint.slicer"; }
  std::string message(int value) const override {
    switch (static_cast<SlicerErrc>(value)) {
      case SlicerErrc::not_found: return "the slicer cannot be run";
      case SlicerErrc::timed_out: return "the slicer timed out";
      case SlicerErrc::failed: return "the slicer failed";
      case SlicerErrc::no_output: return "the slicer wrote no G-code";
      case SlicerErrc::empty_output: return "the slicer's G-code extrudes nothing";
      case SlicerErrc::outside_bed: return "the G-code leaves the bed";
      case SlicerErrc::bad_request: return "nothing to slice";
    }
    return "unknown slicer error";
  }
};

Error slicer_error(SlicerErrc e, std::string message) { return Error{make_error_code(e), std::move(message)}; }

std::string number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

std::vector<std::string> prusaslicer_arguments(const PrinterProfile& p, const SliceRequest& r,
                                               const std::filesystem::path& gcode) {
  const std::string w = number(p.bed_x), d = number(p.bed_y);
  const auto& t = p.temperatures;
  std::vector<std::string> args = {r.executable.empty() ? "prusa-slicer" : r.executable.string(), "--export-gcode"};
  if (p.slicer_config) args.insert(args.end(), {"--load", p.slicer_config->string()});
  args.insert(args.end(), {
      "--bed-shape", "0x0," + w + "x0," + w + "x" + d + ",0x" + d,
      "--max-print-height", number(p.build_height),
      "--nozzle-diameter", number(p.nozzle_diameter),
      "--filament-diameter", number(p.filament_diameter),
      "--filament-type", p.filament_material,
      "--temperature", number(t.nozzle),
      "--first-layer-temperature", number(t.nozzle_first_layer),
      "--bed-temperature", number(t.bed),
      "--first-layer-bed-temperature", number(t.bed_first_layer),
      "--layer-height", number(p.layer_height),
      "--first-layer-height", number(p.layer_height),
      "--start-gcode", p.start_gcode,
      "--end-gcode", p.end_gcode,
      "--gcode-flavor", "marlin2",
      // Parts are placed by our bed layout; a skirt could leave the bed at its edges.
      "--skirts", "0",
      r.supports ? "--support-material" : "--no-support-material",
      "--merge", "--dont-arrange",
      "--output", gcode.string()});
  for (const auto& m : r.models) args.push_back(m.string());
  return args;
}

std::filesystem::path default_cura_definition() { return "/usr/share/cura/resources/definitions/fdmprinter.def.json"; }

std::vector<std::string> curaengine_arguments(const PrinterProfile& p, const SliceRequest& r,
                                              const std::filesystem::path& gcode) {
  const auto& t = p.temperatures;
  std::vector<std::string> args = {r.executable.empty() ? "CuraEngine" : r.executable.string(), "slice", "-j",
                                   p.slicer_config.value_or(default_cura_definition()).string()};
  const std::vector<std::pair<std::string, std::string>> settings = {
      {"machine_width", number(p.bed_x)},
      {"machine_depth", number(p.bed_y)},
      {"machine_height", number(p.build_height)},
      {"machine_nozzle_size", number(p.nozzle_diameter)},
      {"material_diameter", number(p.filament_diameter)},
      {"material_print_temperature", number(t.nozzle)},
      {"material_print_temperature_layer_0", number(t.nozzle_first_layer)},
      {"material_initial_print_temperature", number(t.nozzle)},
      {"material_final_print_temperature", number(t.nozzle)},
      {"material_bed_temperature", number(t.bed)},
      {"material_bed_temperature_layer_0", number(t.bed_first_layer)},
      {"layer_height", number(p.layer_height)},
      {"layer_height_0", number(p.layer_height)},
      {"machine_start_gcode", p.start_gcode},
      {"machine_end_gcode", p.end_gcode},
      {"machine_gcode_flavor", "RepRap (Marlin/Sprinter)"},
      // Our coordinates are the bed's: no centring, no offset to the bed's middle.
      {"machine_center_is_zero", "true"},
      {"center_object", "false"},
      {"adhesion_type", "none"},
      {"support_enable", r.supports ? "true" : "false"},
  };
  for (const auto& [key, value] : settings) args.insert(args.end(), {"-s", key + "=" + value});
  args.insert(args.end(), {"-o", gcode.string(), "-e0"});
  for (const auto& m : r.models) args.insert(args.end(), {"-l", m.string()});
  return args;
}

// The child's exit, or why there is none.
struct ProcessOutcome {
  bool started = false;
  int spawn_errno = 0;
  bool timed_out = false;
  int exit_status = -1;  // when it exited
  int signal = 0;        // when a signal ended it
};

// Runs argv with stdout and stderr sent to log_path; kills it (SIGKILL) at the timeout.
ProcessOutcome run_process(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env,
                           const std::filesystem::path& log_path, std::chrono::milliseconds timeout) {
  ProcessOutcome outcome;
  std::vector<char*> c_argv;
  for (const auto& a : argv) c_argv.push_back(const_cast<char*>(a.c_str()));
  c_argv.push_back(nullptr);
  std::vector<char*> c_env;
  for (char** e = environ; *e != nullptr; ++e) c_env.push_back(*e);
  for (const auto& e : extra_env) c_env.push_back(const_cast<char*>(e.c_str()));
  c_env.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, c_argv[0], &actions, nullptr, c_argv.data(), c_env.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    outcome.spawn_errno = rc;
    return outcome;
  }
  outcome.started = true;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (true) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) return outcome;
    if (std::chrono::steady_clock::now() >= deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      outcome.timed_out = true;
      return outcome;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status)) outcome.exit_status = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) outcome.signal = WTERMSIG(status);
  return outcome;
}

// The last lines of the slicer's log that say something (PrusaSlicer's trace lines skipped).
std::string log_tail(const std::filesystem::path& log_path, std::size_t max_chars) {
  std::ifstream in(log_path);
  std::string line, kept;
  while (std::getline(in, line)) {
    if (line.find("[trace]") != std::string::npos || line.find("[WARNING]") != std::string::npos) continue;
    if (line.size() > 400) line = line.substr(0, 400) + "...";
    kept += line + "\n";
    if (kept.size() > 4 * max_chars) kept.erase(0, kept.size() - 2 * max_chars);
  }
  if (kept.size() > max_chars) kept.erase(0, kept.size() - max_chars);
  return kept;
}

// `; filament used [mm] = 1801.97`
std::optional<double> parse_prusaslicer_filament(const std::string& line) {
  constexpr std::string_view key = "; filament used [mm] =";
  if (line.rfind(key, 0) != 0) return std::nullopt;
  try {
    return std::stod(line.substr(key.size()));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// The estimates live in the last lines; reading the whole file is cheap next to slicing it.
void read_estimates(const std::filesystem::path& gcode, SliceResult& result) {
  std::ifstream in(gcode);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != ';') continue;
    if (const auto t = parse_prusaslicer_time(line)) result.print_time_s = t;
    if (const auto f = parse_prusaslicer_filament(line)) result.filament_mm = *f;
  }
}

std::vector<std::string> slicer_environment(const PrinterProfile& profile) {
  if (profile.slicer != SlicerEngine::curaengine) return {};
  // CuraEngine resolves the definition's parents and extruders through this search path.
  const auto definition = profile.slicer_config.value_or(default_cura_definition());
  const auto resources = definition.parent_path().parent_path();
  return {"CURA_ENGINE_SEARCH_PATH=" + definition.parent_path().string() + ":" + (resources / "extruders").string()};
}

}  // namespace

const std::error_category& slicer_category() noexcept {
  static const SlicerCategory category;
  return category;
}

std::error_code make_error_code(SlicerErrc e) noexcept { return {static_cast<int>(e), slicer_category()}; }

std::optional<double> parse_prusaslicer_time(const std::string& line) {
  constexpr std::string_view key = "; estimated printing time (normal mode) =";
  if (line.rfind(key, 0) != 0) return std::nullopt;
  std::istringstream in(line.substr(key.size()));
  double total = 0.0;
  bool any = false;
  std::string token;
  while (in >> token) {
    const char unit = token.back();
    double value = 0.0;
    try {
      value = std::stod(token.substr(0, token.size() - 1));
    } catch (const std::exception&) {
      return std::nullopt;
    }
    switch (unit) {
      case 'd': total += value * 86400; break;
      case 'h': total += value * 3600; break;
      case 'm': total += value * 60; break;
      case 's': total += value; break;
      default: return std::nullopt;
    }
    any = true;
  }
  return any ? std::optional<double>(total) : std::nullopt;
}

std::vector<std::string> slicer_arguments(const PrinterProfile& profile, const SliceRequest& request,
                                          const std::filesystem::path& gcode_path) {
  return profile.slicer == SlicerEngine::prusaslicer ? prusaslicer_arguments(profile, request, gcode_path)
                                                     : curaengine_arguments(profile, request, gcode_path);
}

std::optional<Error> check_inside_bed(const Toolpath& toolpath, const PrinterProfile& profile, const std::string& source) {
  if (!toolpath.extruded_extents) return std::nullopt;
  const Extents& e = *toolpath.extruded_extents;
  // Slicers round coordinates to a few micrometres.
  constexpr double slack = 1e-3;
  if (e.min_x < -slack || e.min_y < -slack || e.max_x > profile.bed_x + slack || e.max_y > profile.bed_y + slack ||
      e.max_z > profile.build_height + slack) {
    std::ostringstream msg;
    msg << source << ": extrusions span x " << e.min_x << ".." << e.max_x << ", y " << e.min_y << ".." << e.max_y
        << ", z up to " << e.max_z << " mm, outside the bed of " << profile.name << " (" << profile.bed_x << " x "
        << profile.bed_y << " x " << profile.build_height << " mm)";
    return slicer_error(SlicerErrc::outside_bed, msg.str());
  }
  return std::nullopt;
}

Result<SliceResult> slice(const PrinterProfile& profile, const SliceRequest& request) {
  if (request.models.empty()) return slicer_error(SlicerErrc::bad_request, "no model to slice for " + request.output.string());
  for (const auto& m : request.models) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(m, ec))
      return slicer_error(SlicerErrc::bad_request, m.string() + ": no such model file");
  }
  const std::string suffix = ".partial." + std::to_string(::getpid()) + ".gcode";
  const std::filesystem::path temp = request.output.string() + suffix;
  const std::filesystem::path log_path = request.output.string() + ".slicer.log";
  std::error_code ignored;
  std::filesystem::remove(temp, ignored);
  const auto argv = slicer_arguments(profile, request, temp);
  const ProcessOutcome run = run_process(argv, slicer_environment(profile), log_path, request.timeout);
  const std::string log = log_tail(log_path, 2000);
  std::filesystem::remove(log_path, ignored);
  auto fail = [&](SlicerErrc e, const std::string& what) {
    std::filesystem::remove(temp, ignored);
    return slicer_error(e, what + (log.empty() ? "" : "; the slicer said:\n" + log));
  };
  const std::string who = argv[0] + " (" + to_string(profile.slicer) + ")";
  if (!run.started)
    return slicer_error(SlicerErrc::not_found, "cannot run " + who + ": " + std::strerror(run.spawn_errno));
  if (run.timed_out)
    return fail(SlicerErrc::timed_out, who + " was killed after " + std::to_string(request.timeout.count()) + " ms");
  if (run.signal != 0) return fail(SlicerErrc::failed, who + " was killed by signal " + std::to_string(run.signal));
  if (run.exit_status != 0) {
    // PrusaSlicer aborts (134) with "Objects could not fit on the bed".
    return fail(SlicerErrc::failed, who + " exited with status " + std::to_string(run.exit_status) +
                                        (run.exit_status == 134 ? " (objects do not fit the print volume?)" : ""));
  }
  if (!std::filesystem::is_regular_file(temp, ignored)) return fail(SlicerErrc::no_output, who + " wrote no G-code");
  auto toolpath = read_toolpath(temp);
  if (!toolpath) return fail(SlicerErrc::failed, toolpath.error().message);
  if (toolpath->layers.empty())
    return fail(SlicerErrc::empty_output, who + " wrote G-code that extrudes nothing (empty or unloadable model?)");
  if (auto outside = check_inside_bed(*toolpath, profile, request.output.string())) {
    std::filesystem::remove(temp, ignored);
    return *outside;
  }
  SliceResult result;
  result.filament_mm = toolpath->filament_length;
  read_estimates(temp, result);
  if (!result.print_time_s && toolpath->last_time_elapsed) result.print_time_s = toolpath->last_time_elapsed;
  std::error_code rename_error;
  std::filesystem::rename(temp, request.output, rename_error);
  if (rename_error)
    return fail(SlicerErrc::no_output, "cannot move the G-code to " + request.output.string() + ": " + rename_error.message());
  result.gcode = request.output;
  result.toolpath = std::move(*toolpath);
  result.slicer_log = log;
  return result;
}

}  // namespace splitprint::printer
