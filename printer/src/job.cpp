#include <splitprint/printer/gcode_line.hpp>
#include <splitprint/printer/job.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace splitprint::printer {
namespace {

using Clock = std::chrono::steady_clock;

// Lines handed to the link ahead of the window: enough to keep it full, few enough that a pause
// or cancel takes effect within a few lines.
constexpr std::size_t lookahead = 8;
constexpr std::size_t max_line_length = 65536;

std::string number_text(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

// "X1.5" for the move back after a pause.
std::string word(char letter, double v) {
  return std::string(1, letter).append(number_text(std::round(v * 1000) / 1000));  // not `+`: GCC 12 -Wrestrict
}

}  // namespace

const char* to_string(JobState state) {
  switch (state) {
    case JobState::idle: return "idle";
    case JobState::running: return "printing";
    case JobState::pausing: return "pausing";
    case JobState::paused: return "paused";
    case JobState::resuming: return "resuming";
    case JobState::cancelling: return "cancelling";
    case JobState::finished: return "finished";
    case JobState::cancelled: return "cancelled";
    case JobState::failed: return "failed";
  }
  return "unknown";
}

GcodeFile gcode_from_text(std::string_view text, std::string name) {
  GcodeFile out;
  out.name = std::move(name);
  std::size_t line_number = 0;
  while (!text.empty()) {
    const auto newline = text.find('\n');
    const std::string_view raw = text.substr(0, newline);
    ++line_number;
    std::string command = strip_gcode_line(raw);
    if (!command.empty()) {
      out.commands.push_back(std::move(command));
      out.file_lines.push_back(line_number);
    }
    if (newline == std::string_view::npos) break;
    text.remove_prefix(newline + 1);
  }
  return out;
}

Result<GcodeFile> read_gcode_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(Errc::malformed_gcode, "cannot read " + path.string() + ": " + std::strerror(errno));
  GcodeFile out;
  out.name = path.string();
  std::string raw;
  std::size_t line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    if (raw.size() > max_line_length)
      return make_error(Errc::malformed_gcode, path.string() + ": line " + std::to_string(line_number) + " is longer than " +
                                                   std::to_string(max_line_length) + " characters; not a G-code file");
    std::string command = strip_gcode_line(raw);
    if (command.empty()) continue;
    out.commands.push_back(std::move(command));
    out.file_lines.push_back(line_number);
  }
  if (in.bad()) return make_error(Errc::malformed_gcode, "cannot read " + path.string() + ": read error");
  if (out.commands.empty()) return make_error(Errc::malformed_gcode, path.string() + " has no G-code commands");
  return out;
}

Error check_temperature_limits(const GcodeFile& gcode, const TemperatureLimits& limits) {
  for (std::size_t i = 0; i < gcode.commands.size(); ++i) {
    const auto parsed = parse_gcode_command(gcode.commands[i]);
    if (!parsed || parsed->letter != 'M') continue;
    const char* heater = nullptr;
    double limit = 0;
    switch (parsed->number) {
      case 104: case 109: heater = "hotend"; limit = limits.max_hotend; break;
      case 140: case 190: heater = "bed"; limit = limits.max_bed; break;
      case 141: case 191: heater = "chamber"; limit = limits.max_chamber; break;
      default: continue;
    }
    for (const char letter : {'S', 'R'}) {
      const auto value = parsed->value(letter);
      if (value && *value > limit)
        return make_error(Errc::temperature_limit,
                          gcode.name + ":" + std::to_string(gcode.file_lines[i]) + ": \"" + gcode.commands[i] + "\" asks for " +
                              number_text(*value) + " °C, above the " + heater + " limit of " + number_text(limit) +
                              " °C; nothing was sent");
    }
  }
  return {};
}

Job::Job(Link& link, GcodeFile gcode, JobOptions options)
    : link_(link), gcode_(std::move(gcode)), options_(std::move(options)) {
  bytes_before_.reserve(gcode_.commands.size() + 1);
  std::uint64_t bytes = 0;
  bytes_before_.push_back(0);
  for (const auto& c : gcode_.commands) bytes_before_.push_back(bytes += c.size() + 1);
  progress_.lines_total = gcode_.commands.size();
  progress_.bytes_total = bytes;
}

void Job::emergency_stop() {
  emergency_requested_ = true;
  link_.emergency_stop();
}

JobProgress Job::progress() const {
  std::lock_guard lock(mutex_);
  return progress_;
}

JobState Job::state() const {
  std::lock_guard lock(mutex_);
  return progress_.state;
}

void Job::set_state(JobState state) {
  {
    std::lock_guard lock(mutex_);
    progress_.state = state;
  }
  report_progress(true);
}

void Job::report_progress(bool force) {
  const auto now = Clock::now();
  if (!force && now - last_report_ < options_.progress_interval) return;
  last_report_ = now;
  JobProgress snapshot;
  {
    std::lock_guard lock(mutex_);
    const auto done = static_cast<std::size_t>(highest_sent_ + 1);
    progress_.lines_done = done;
    progress_.bytes_done = bytes_before_[done];
    progress_.percent = progress_.bytes_total ? 100.0 * static_cast<double>(progress_.bytes_done) /
                                                    static_cast<double>(progress_.bytes_total)
                                              : 100.0;
    progress_.elapsed_s = std::chrono::duration<double>(now - started_).count();
    if (progress_.bytes_done > 0 && progress_.bytes_done < progress_.bytes_total)
      progress_.remaining_s = progress_.elapsed_s * static_cast<double>(progress_.bytes_total - progress_.bytes_done) /
                              static_cast<double>(progress_.bytes_done);
    else
      progress_.remaining_s.reset();
    progress_.hotend_target = hotend_target_;
    progress_.bed_target = bed_target_;
    snapshot = progress_;
  }
  if (on_progress) on_progress(snapshot);
}

std::string Job::where() const {
  if (highest_sent_ < 0) return "before the first line of " + gcode_.name;
  return "after line " + std::to_string(gcode_.file_lines[static_cast<std::size_t>(highest_sent_)]) + " of " + gcode_.name;
}

Error Job::fail(Error error) {
  set_state(JobState::failed);
  return error;
}

void Job::track(const std::string& command) {
  const auto parsed = parse_gcode_command(command);
  if (!parsed) return;
  const GcodeCommand& c = *parsed;
  if (c.letter == 'G') {
    switch (c.number) {
      case 90: relative_xyz_ = false; break;
      case 91: relative_xyz_ = true; break;
      case 0: case 1: case 2: case 3:
        for (const auto& [letter, field] : {std::pair{'X', &position_.x}, std::pair{'Y', &position_.y}, std::pair{'Z', &position_.z}})
          if (const auto v = c.value(letter)) *field = relative_xyz_ ? *field + *v : *v;
        break;
      case 92:
        for (const auto& [letter, field] : {std::pair{'X', &position_.x}, std::pair{'Y', &position_.y}, std::pair{'Z', &position_.z}})
          if (const auto v = c.value(letter)) *field = *v;
        break;
      case 28: {
        const bool all = !c.has('X') && !c.has('Y') && !c.has('Z');
        if (all || c.has('X')) position_.x = 0;
        if (all || c.has('Y')) position_.y = 0;
        if (all || c.has('Z')) position_.z = 0;
        break;
      }
      default: break;
    }
  } else if (c.letter == 'M') {
    if ((c.number == 104 || c.number == 109) && (c.value('S') || c.value('R'))) hotend_target_ = c.value('S') ? c.value('S') : c.value('R');
    if ((c.number == 140 || c.number == 190) && (c.value('S') || c.value('R'))) bed_target_ = c.value('S') ? c.value('S') : c.value('R');
  }
}

void Job::on_link_response(const Response& response) {
  if (response.kind != ResponseKind::action) return;
  if (response.text == "pause") pause_requested_ = true;
  if (response.text == "resume") resume_requested_ = true;
  if (response.text == "cancel") cancel_requested_ = true;
}

void Job::queue_next_lines() {
  while (link_.queued() < lookahead && next_to_queue_ < gcode_.commands.size()) {
    link_.send(gcode_.commands[next_to_queue_], static_cast<std::int64_t>(next_to_queue_));
    ++next_to_queue_;
  }
}

// The moves queued so far finish (M400), then the head lifts and parks; the position and heater
// targets stay remembered for resume.
void Job::begin_pause() {
  paused_at_ = position_;
  if (const auto first_unsent = link_.drop_queued()) next_to_queue_ = static_cast<std::size_t>(*first_unsent);
  for (const std::string& command :
       {std::string("M400"), std::string("G91"), "G1 " + word('Z', options_.park_lift_mm) + " F" + number_text(options_.z_feed),
        std::string("G90"),
        "G1 " + word('X', options_.park_x) + " " + word('Y', options_.park_y) + " F" + number_text(options_.travel_feed)})
    link_.send(command);
  set_state(JobState::pausing);
}

// Heaters back to their targets, the head back over the remembered position and down to it, the
// job's positioning mode restored; then the job continues where it stopped.
void Job::begin_resume() {
  if (hotend_target_ && *hotend_target_ > 0) link_.send("M109 S" + number_text(*hotend_target_));
  if (bed_target_ && *bed_target_ > 0) link_.send("M190 S" + number_text(*bed_target_));
  link_.send("G90");
  link_.send("G1 " + word('X', paused_at_.x) + " " + word('Y', paused_at_.y) + " F" + number_text(options_.travel_feed));
  link_.send("G1 " + word('Z', paused_at_.z) + " F" + number_text(options_.z_feed));
  if (relative_xyz_) link_.send("G91");
  set_state(JobState::resuming);
}

void Job::begin_cancel() {
  if (const auto first_unsent = link_.drop_queued()) next_to_queue_ = static_cast<std::size_t>(*first_unsent);
  for (const auto& command : options_.cancel_gcode) link_.send(command);
  set_state(JobState::cancelling);
}

Error Job::run() {
  if (auto error = check_temperature_limits(gcode_, options_.limits)) return fail(std::move(error));
  started_ = Clock::now();
  auto chained_response = link_.on_response;
  link_.on_response = [this, chained_response](const Response& r) {
    on_link_response(r);
    if (chained_response) chained_response(r);
  };
  auto chained_sent = link_.on_sent;
  link_.on_sent = [this, chained_sent](std::int64_t tag) {
    if (tag >= 0 && static_cast<std::size_t>(tag) < gcode_.commands.size()) {
      highest_sent_ = std::max(highest_sent_, tag);
      track(gcode_.commands[static_cast<std::size_t>(tag)]);
    }
    if (chained_sent) chained_sent(tag);
  };
  set_state(JobState::running);
  while (true) {
    if (emergency_requested_)
      return fail(make_error(Errc::printer_halted, "emergency stop (M112) sent " + where()));
    const JobState current = state();
    if (cancel_requested_ && current != JobState::cancelling) begin_cancel();
    if (pause_requested_.exchange(false) && current == JobState::running) begin_pause();
    if (resume_requested_.exchange(false) && current == JobState::paused) begin_resume();
    if (state() == JobState::running) queue_next_lines();
    if (auto error = link_.pump(std::chrono::milliseconds(20))) {
      if (emergency_requested_) continue;
      error.message += " (" + where() + ")";
      return fail(std::move(error));
    }
    if (link_.idle()) {
      switch (state()) {
        case JobState::running:
          if (next_to_queue_ == gcode_.commands.size()) {
            set_state(JobState::finished);
            return {};
          }
          break;
        case JobState::pausing: set_state(JobState::paused); break;
        case JobState::resuming: set_state(JobState::running); break;
        case JobState::cancelling:
          set_state(JobState::cancelled);
          return make_error(Errc::cancelled, "the job was cancelled " + where() + "; heaters and motors are off");
        default: break;
      }
    }
    report_progress(false);
  }
}

}  // namespace splitprint::printer
