#pragma once
// The job layer: streams a G-code file through a Link with job control (pause with park, resume,
// cancel with safe end G-code, emergency stop), temperature limits, and progress. run() works in
// the calling thread; pause/resume/cancel/emergency_stop and progress() may come from any thread.

#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/link.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace splitprint::printer {

// The printer profile's limits that the job enforces (°C).
struct TemperatureLimits {
  double max_hotend = 285;
  double max_bed = 120;
  double max_chamber = 70;
};

struct JobOptions {
  TemperatureLimits limits;
  double park_lift_mm = 10;      // relative Z lift when pausing
  double park_x = 0;             // where the head waits during a pause
  double park_y = 0;
  double travel_feed = 6000;     // mm/min for park/return moves
  double z_feed = 600;
  // Heaters, fan and motors off: sent when a job is cancelled.
  std::vector<std::string> cancel_gcode = {"M104 S0", "M140 S0", "M107", "M84"};
  // How often on_progress is called while streaming.
  std::chrono::milliseconds progress_interval{250};
};

enum class JobState { idle, running, pausing, paused, resuming, cancelling, finished, cancelled, failed };
const char* to_string(JobState state);

struct JobProgress {
  JobState state = JobState::idle;
  std::size_t lines_done = 0;   // job lines written to the printer
  std::size_t lines_total = 0;
  std::uint64_t bytes_done = 0;
  std::uint64_t bytes_total = 0;
  double percent = 0;           // by bytes
  double elapsed_s = 0;
  std::optional<double> remaining_s;  // extrapolated from the rate so far
  std::optional<double> hotend_target, bed_target;  // last targets the job set
};

// The executable commands of a G-code file, comments and blank lines dropped.
struct GcodeFile {
  std::string name;                    // for messages
  std::vector<std::string> commands;
  std::vector<std::size_t> file_lines;  // 1-based line of each command in the file
};

// Reads a G-code file, or fails naming the file and reason (unreadable, empty, a line too long).
Result<GcodeFile> read_gcode_file(const std::filesystem::path& path);
// The same from text (tests, stdin).
GcodeFile gcode_from_text(std::string_view text, std::string name);

// Refuses the first command that sets a hotend, bed or chamber temperature beyond the limits,
// naming its file line.
Error check_temperature_limits(const GcodeFile& gcode, const TemperatureLimits& limits);

class Job {
 public:
  Job(Link& link, GcodeFile gcode, JobOptions options = {});

  // Streams every command and waits until the printer has answered the last one. The link must be
  // connected. Fails with the reason (limits, printer error, timeout, cancelled, ...).
  Error run();

  void pause() { pause_requested_ = true; }
  void resume() { resume_requested_ = true; }
  void cancel() { cancel_requested_ = true; }
  // M112 at once, then the job fails.
  void emergency_stop();

  JobProgress progress() const;
  std::function<void(const JobProgress&)> on_progress;

 private:
  void queue_next_lines();
  void begin_pause();
  void begin_resume();
  void begin_cancel();
  void track(const std::string& command);
  void on_link_response(const Response& response);
  void set_state(JobState state);
  JobState state() const;
  void report_progress(bool force);
  Error fail(Error error);
  std::string where() const;

  Link& link_;
  GcodeFile gcode_;
  JobOptions options_;
  std::vector<std::uint64_t> bytes_before_;  // bytes of commands before index i

  std::atomic<bool> pause_requested_{false}, resume_requested_{false}, cancel_requested_{false},
      emergency_requested_{false};

  std::size_t next_to_queue_ = 0;      // next job command to hand to the link
  std::int64_t highest_sent_ = -1;     // highest job command index written

  // Modal state, position and targets of the commands sent, to restore after a pause.
  bool relative_xyz_ = false;
  Position position_;
  std::optional<double> hotend_target_, bed_target_;
  Position paused_at_;

  mutable std::mutex mutex_;  // guards progress_
  JobProgress progress_;
  std::chrono::steady_clock::time_point started_{}, last_report_{};
};

}  // namespace splitprint::printer
