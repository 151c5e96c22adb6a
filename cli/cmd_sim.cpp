// `splitprint sim [--link PATH] [--baud B] [--speed F] [--bufsize N] [--advanced-ok] [--faults ...]
// [--seed S] [--log FILE]`: a simulated Marlin 2 printer on a pseudo-terminal, until SIGINT/SIGTERM.

#include "commands.hpp"

#include <splitprint/printer/sim_pty.hpp>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

namespace splitprint::cli {
namespace {

struct SimOptions {
  std::string link;
  long baud = 115200;
  double speed = 1.0;
  int bufsize = 4;
  int planner_blocks = 16;
  std::size_t rx_buffer = 128;
  bool advanced_ok = false;
  bool reset_on_open = false;
  std::string faults;
  std::uint64_t seed = 1;
  std::string log;
};

volatile std::sig_atomic_t stop_requested = 0;

// A C-linkage name is global even inside an unnamed namespace: keep it unique to this command.
extern "C" void sim_stop_on_signal(int) { stop_requested = 1; }

void run_sim(const SimOptions& o) {
  printer::SimConfig config;
  config.baud = o.baud;
  config.speed = o.speed;
  config.bufsize = o.bufsize;
  config.planner_blocks = o.planner_blocks;
  config.rx_buffer = o.rx_buffer;
  config.advanced_ok = o.advanced_ok;
  config.seed = o.seed;
  const auto faults = printer::parse_sim_faults(o.faults);
  if (!faults) throw CommandFailed(faults.error().message, 2);
  config.faults = *faults;

  std::ofstream log;
  if (!o.log.empty()) {
    log.open(o.log, std::ios::out | std::ios::trunc);
    if (!log) throw CommandFailed("cannot write the log file " + o.log, 2);
  }
  auto pty = printer::SimPty::open(o.link.empty() ? std::nullopt : std::optional<std::filesystem::path>(o.link));
  if (!pty) throw CommandFailed(pty.error().message, 2);

  std::signal(SIGINT, sim_stop_on_signal);
  std::signal(SIGTERM, sim_stop_on_signal);
  std::signal(SIGPIPE, SIG_IGN);

  // The first line of stdout is the port to open; it is printed once the port (and the link) exist,
  // so it doubles as the ready signal. A renewed port (close-at) is printed the same way.
  std::printf("%s\n", pty->path().c_str());
  std::fflush(stdout);
  std::fprintf(stderr, "splitprint sim: Marlin 2 on %s%s%s, %ld baud, speed %g, BUFSIZE %d%s%s\n",
               pty->path().c_str(), o.link.empty() ? "" : " via ", o.link.c_str(), o.baud, o.speed, o.bufsize,
               o.advanced_ok ? ", ADVANCED_OK" : "", config.faults.any() ? ", faults on" : "");

  printer::SimPrinter sim(config);
  std::size_t executed = 0;
  printer::SimServeOptions serve;
  serve.reset_on_open = o.reset_on_open;
  serve.on_executed = [&](const std::vector<std::string>& commands) {
    executed += commands.size();
    if (!log.is_open()) return;
    for (const auto& command : commands) log << command << '\n';
    log.flush();  // readable while the simulation runs
  };
  serve.on_renewed = [](const std::string& path) {
    std::printf("%s\n", path.c_str());
    std::fflush(stdout);
  };
  const std::error_code e = printer::serve_sim(sim, *pty, stop_requested, serve);
  if (log.is_open()) {
    log.flush();
    if (!log) throw CommandFailed("writing the log file " + o.log + " failed", 2);
  }
  if (e) throw CommandFailed("the simulated printer's pseudo-terminal failed: " + e.message());
  std::fprintf(stderr, "splitprint sim: stopped after %zu executed commands\n", executed);
}

}  // namespace

void add_sim_command(CLI::App& app) {
  auto options = std::make_shared<SimOptions>();
  auto* cmd = app.add_subcommand("sim", "Run a simulated Marlin 2 printer on a pseudo-terminal until SIGINT/SIGTERM");
  cmd->add_option("--link", options->link, "Make PATH a symlink to the pseudo-terminal (removed on exit)");
  cmd->add_option("--baud", options->baud, "Wire speed: 10 bits per byte each way; 0 for no limit")
      ->check(CLI::Range(0L, 4'000'000L))
      ->capture_default_str();
  cmd->add_option("--speed", options->speed, "Run moves, dwells, homing and heating this many times faster")
      ->check(CLI::Range(0.001, 1e6))
      ->capture_default_str();
  cmd->add_option("--bufsize", options->bufsize, "Firmware command buffer (Marlin BUFSIZE)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--planner-blocks", options->planner_blocks, "Planner queue (Marlin BLOCK_BUFFER_SIZE)")
      ->check(CLI::Range(2, 256))
      ->capture_default_str();
  cmd->add_option("--rx-buffer", options->rx_buffer, "UART receive buffer in bytes; bytes beyond it are lost")
      ->check(CLI::Range(std::size_t{16}, std::size_t{65536}))
      ->capture_default_str();
  cmd->add_flag("--advanced-ok", options->advanced_ok, "Answer `ok N<line> P<planner free> B<buffer free>`");
  cmd->add_flag("--reset-on-open", options->reset_on_open,
                "Restart the firmware (`start`) whenever a host opens the port, as Arduino boards do");
  cmd->add_option("--faults", options->faults, "Faults to inject (see below)");
  cmd->add_option("--seed", options->seed, "Seed of the fault dice")->capture_default_str();
  cmd->add_option("--log", options->log, "Write every executed command, in order, to FILE");
  cmd->footer(printer::sim_faults_help() +
              "\nThe first line on stdout is the pseudo-terminal's path, printed once it (and --link) are\n"
              "ready; after a close-at fault the new path follows on another line.\n");
  cmd->callback([options] { run_sim(*options); });
}

}  // namespace splitprint::cli
