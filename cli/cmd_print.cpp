// `splitprint print FILE.gcode --port PATH|tcp://host:port [--baud B] [--buffer N]`: streams a job
// with a progress line; exits non-zero with the reason when the job fails. Ctrl-C cancels (safe end
// G-code); a second Ctrl-C sends M112.

#include "commands.hpp"

#include <splitprint/printer/job.hpp>
#include <splitprint/printer/link.hpp>
#include <splitprint/printer/transport.hpp>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>

namespace splitprint::cli {
namespace {

struct PrintOptions {
  std::string file;
  std::string port;
  int baud = 115200;
  int buffer = 0;
  double timeout_s = 10;
  bool verbose = false;
  bool quiet = false;
  double max_hotend = printer::TemperatureLimits{}.max_hotend;
  double max_bed = printer::TemperatureLimits{}.max_bed;
};

std::atomic<int> interrupts{0};
extern "C" void count_interrupt(int) { interrupts.fetch_add(1); }

std::string duration_text(double seconds) {
  const auto s = static_cast<long>(std::lround(seconds));
  char out[32];
  std::snprintf(out, sizeof out, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return out;
}

// One status line: redrawn in place on a terminal, printed every 10% otherwise.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled), terminal_(::isatty(STDERR_FILENO) != 0) {}

  void show(const printer::JobProgress& p) {
    if (!enabled_) return;
    const int decile = static_cast<int>(p.percent / 10);
    if (!terminal_ && decile == last_decile_ && p.state == last_state_) return;
    last_decile_ = decile;
    last_state_ = p.state;
    std::fprintf(stderr, "%s%-10s %5.1f%%  %zu/%zu lines  %s elapsed  %s left", terminal_ ? "\r" : "",
                 printer::to_string(p.state), p.percent, p.lines_done, p.lines_total, duration_text(p.elapsed_s).c_str(),
                 p.remaining_s ? duration_text(*p.remaining_s).c_str() : "-");
    if (!terminal_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
  void end() {
    if (enabled_ && terminal_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_;
  bool terminal_;
  int last_decile_ = -1;
  printer::JobState last_state_ = printer::JobState::idle;
};

void run_print(const PrintOptions& o) {
  auto gcode = printer::read_gcode_file(o.file);
  if (!gcode) throw CommandFailed(gcode.error().message, 2);
  printer::TemperatureLimits limits{o.max_hotend, o.max_bed, printer::TemperatureLimits{}.max_chamber};
  if (auto error = printer::check_temperature_limits(*gcode, limits)) throw CommandFailed(error.message, 2);

  auto transport = printer::make_transport(o.port, o.baud);
  if (!transport) throw CommandFailed(transport.error().message, 2);
  printer::LinkOptions link_options;
  link_options.receive_buffer = o.buffer;
  link_options.answer_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(o.timeout_s * 1000));
  printer::Link link(**transport, link_options);
  if (o.verbose)
    link.on_traffic = [](std::string_view direction, std::string_view line) {
      std::cerr << direction << ' ' << line << '\n';
    };
  if (auto error = link.connect()) throw CommandFailed(error.message, error.code == printer::Errc::open_failed ? 2 : 1);

  printer::JobOptions job_options;
  job_options.limits = limits;
  printer::Job job(link, std::move(*gcode), job_options);
  ProgressLine progress(!o.quiet && !o.verbose);
  int handled_interrupts = 0;
  job.on_progress = [&](const printer::JobProgress& p) {
    const int seen = interrupts.load();
    if (seen > handled_interrupts) {
      if (handled_interrupts == 0) job.cancel();
      if (seen >= 2) job.emergency_stop();
      handled_interrupts = seen;
    }
    progress.show(p);
  };
  std::signal(SIGINT, count_interrupt);
  std::signal(SIGTERM, count_interrupt);
  std::signal(SIGPIPE, SIG_IGN);

  const auto error = job.run();
  progress.end();
  const auto p = job.progress();
  const auto& stats = link.statistics();
  const auto& firmware = link.firmware();
  std::printf("%s: %zu/%zu lines, %llu bytes in %.2f s (%.0f lines/s); %d in flight%s; %llu resends, %llu ignored, "
              "%llu pokes, %llu reconnects\n",
              printer::to_string(p.state), p.lines_done, p.lines_total, static_cast<unsigned long long>(p.bytes_done),
              p.elapsed_s, p.elapsed_s > 0 ? static_cast<double>(p.lines_done) / p.elapsed_s : 0.0,
              firmware.buffer_capacity, firmware.advanced_ok ? " (ADVANCED_OK)" : "",
              static_cast<unsigned long long>(stats.resends_acted), static_cast<unsigned long long>(stats.resends_ignored),
              static_cast<unsigned long long>(stats.pokes), static_cast<unsigned long long>(stats.reconnects));
  std::fflush(stdout);
  if (error) throw CommandFailed(error.message, 1);
}

}  // namespace

void add_print_command(CLI::App& app) {
  auto options = std::make_shared<PrintOptions>();
  auto* cmd = app.add_subcommand("print", "Stream a G-code file to a printer (serial port, pty or tcp://host:port)");
  cmd->add_option("file", options->file, "G-code file")->required();
  cmd->add_option("--port", options->port, "Serial port, pty, or tcp://host:port")->required();
  cmd->add_option("--baud", options->baud, "Baud rate")->capture_default_str()->check(positive_number());
  cmd->add_option("--buffer", options->buffer,
                  "Commands the firmware buffers (Marlin BUFSIZE); 0: learn from ADVANCED_OK, else one in flight")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd->add_option("--timeout", options->timeout_s, "Seconds without an answer before poking with M105")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 3600.0));
  cmd->add_option("--max-hotend", options->max_hotend, "Refuse hotend temperatures above this (°C)")->capture_default_str();
  cmd->add_option("--max-bed", options->max_bed, "Refuse bed temperatures above this (°C)")->capture_default_str();
  cmd->add_flag("--verbose,-v", options->verbose, "Show every line sent and received on stderr");
  cmd->add_flag("--quiet,-q", options->quiet, "No progress line");
  cmd->callback([options] { run_print(*options); });
}

}  // namespace splitprint::cli
