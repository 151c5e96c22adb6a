// `splitprint prepare MODEL --profile P --out DIR [--theta DEG]`: model to print-ready G-code
// (printer::prepare_job does the work; this file parses options and prints the summary).

#include "commands.hpp"
#include "model_options.hpp"

#include <splitprint/printer/prepare_job.hpp>
#include <splitprint/printer/profile.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

namespace splitprint::cli {
namespace {

// SIGINT/SIGTERM cancel the job through its progress callback, so its temporary folder is removed.
volatile std::sig_atomic_t stop_requested = 0;
extern "C" void request_stop(int) { stop_requested = 1; }

struct PrepareCommand {
  ModelOptions model;
  std::string profile;
  std::string out;
  double theta_crit_deg = 0.0;  // 0: the profile's
  int cuts = 0;
  std::uint64_t seed = 1;
  int attempts = 3;
  int threads = 0;
  double gap = 5.0;
  bool no_supported = false;
};

int exit_code_for(const std::error_code& code) {
  using printer::PrepareErrc;
  if (code == PrepareErrc::no_partition) return 4;  // as `splitprint partition`
  if (code == PrepareErrc::invalid_mesh) return 3;
  if (code == PrepareErrc::unwritable) return 2;
  if (code == PrepareErrc::cancelled) return 130;
  return 1;
}

std::string minutes(const std::optional<double>& seconds) {
  if (!seconds) return "?";
  char text[32];
  std::snprintf(text, sizeof text, "%.0f min", *seconds / 60.0);
  return text;
}

void print_summary(const printer::PreparedJob& job) {
  const auto skipped = std::count_if(job.parts.begin(), job.parts.end(), [](const auto& p) { return p.skipped; });
  std::printf("%zu parts (%td crumbs left out) on %zu plates in %s (theta_crit %.1f deg)\n", job.parts.size(),
              skipped, job.plates.size(), job.folder.c_str(), job.theta_crit_deg);
  for (const auto& plate : job.plates) {
    const auto& c = plate.check;
    std::printf("  %s: %zu parts, fill %.0f%%, %s, %.0f mm filament; %s (%.1f mm in %d short runs, longest %.2f mm)\n",
                plate.file.c_str(), plate.parts.size(), 100.0 * plate.fill_ratio, minutes(plate.print_time_s).c_str(),
                plate.filament_mm, c.support_free() ? "support-free" : "OVERHANGS", c.unsupported_mm, c.violations,
                c.longest_run_mm);
  }
  if (job.attempts.size() > 1) {
    std::printf("  partition seed %llu kept, of %zu tried:", static_cast<unsigned long long>(job.seed), job.attempts.size());
    for (const auto& a : job.attempts) {
      if (!a.error.empty())
        std::printf(" seed %llu failed (%s);", static_cast<unsigned long long>(a.seed), a.error.c_str());
      else
        std::printf(" seed %llu %s (longest run %.2f mm);", static_cast<unsigned long long>(a.seed),
                    a.support_free ? "support-free" : "overhangs", a.longest_run_mm);
    }
    std::printf("\n");
  }
  for (const auto& part : job.parts) {
    if (part.ridges > 0)
      std::printf("  note: %s has %d sharp ridges leaning beyond theta_crit (the slicer may lay strands in the air "
                  "there; see `splitprint check`)\n",
                  part.file.c_str(), part.ridges);
  }
  std::printf("partitioned: %s, %.0f mm filament, %zu plates, %s\n", minutes(job.print_time_s).c_str(),
              job.filament_mm, job.plates.size(), job.support_free ? "support-free" : "OVERHANGS FOUND");
  if (!job.supported) return;
  const auto& s = *job.supported;
  if (!s.error.empty()) {
    std::printf("supported (whole model): not sliced: %s\n", s.error.c_str());
    return;
  }
  std::printf("supported (whole model): %s, %.0f mm filament, 1 plate, %.0f mm2 of %.0f mm2 surface needs support\n",
              minutes(s.print_time_s).c_str(), s.filament_mm, s.support_contact_area_mm2, s.surface_area_mm2);
}

void run(const PrepareCommand& command) {
  const auto profile = printer::load_profile(command.profile);
  if (!profile) throw CommandFailed(profile.error().message, 2);
  const LoadedModel loaded = command.model.load();

  printer::PrepareOptions options;
  options.source = command.model.model;
  if (command.theta_crit_deg != 0.0) options.theta_crit_deg = command.theta_crit_deg;
  options.cut_budget = command.cuts;
  options.seed = command.seed;
  options.attempts = command.attempts;
  options.threads = command.threads;
  options.gap = command.gap;
  options.compare_supported = !command.no_supported;
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  auto last_report = std::chrono::steady_clock::now();
  options.progress = [&](double fraction, std::string_view stage) {
    if (stop_requested) return false;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_report >= std::chrono::seconds(1)) {
      std::cerr << "splitprint: prepare: " << static_cast<int>(100.0 * fraction) << "%, " << stage << "\n";
      last_report = now;
    }
    return true;
  };
  const auto job = printer::prepare_job(loaded.mesh, *profile, command.out, options);
  if (!job) throw CommandFailed(job.error().message + "; nothing written", exit_code_for(job.error().code));
  print_summary(*job);
}

}  // namespace

void add_prepare_command(CLI::App& app) {
  auto command = std::make_shared<PrepareCommand>();
  CLI::App* sub = app.add_subcommand(
      "prepare", "Partition a model, lay the parts out on plates and slice them without support (docs/PREPARE.md)");
  command->model.add_to(*sub);
  sub->add_option("--profile", command->profile, "Printer profile (JSON, docs/PROFILES.md)")->required()->type_name("P");
  sub->add_option("--out", command->out, "Output folder (replaced atomically)")->required()->type_name("DIR");
  sub->add_option("--theta", command->theta_crit_deg, "Critical protrusion angle in degrees (default: the profile's)")
      ->check(CLI::Range(90.0, 180.0))
      ->type_name("DEG");
  sub->add_option("--cuts", command->cuts, "Partition cut budget (default 3000 at θcrit ≤ 142.5°, else 1000)")
      ->check(positive_number())
      ->type_name("N");
  sub->add_option("--seed", command->seed, "Partition random seed")->type_name("S");
  sub->add_option("--attempts", command->attempts,
                  "Partition seeds tried (--seed, --seed + 1, ...) until every plate is support-free (default 3)")
      ->check(positive_number())
      ->type_name("N");
  sub->add_option("--threads", command->threads, "Partition search threads (default: every core)")
      ->check(non_negative_number())
      ->type_name("N");
  sub->add_option("--gap", command->gap, "Gap between parts on a plate in mm (default 5)")
      ->check(non_negative_number())
      ->type_name("MM");
  sub->add_flag("--no-supported", command->no_supported,
                "Skip slicing the whole model with support for comparison");
  sub->callback([command] { run(*command); });
}

}  // namespace splitprint::cli
