#include <splitprint/printer/sim_printer.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace splitprint::printer {
namespace {

using namespace std::chrono_literals;

// Marlin's defaults (Configuration.h / Configuration_adv.h) where the sim mirrors one.
constexpr SimTime kKeepaliveInterval = 2s;   // DEFAULT_KEEPALIVE_INTERVAL
constexpr SimTime kHeatReportInterval = 1s;  // wait_for_hotend's report period
constexpr SimTime kBootTime = 300ms;         // bootloader + setup(): bytes arriving meanwhile are lost
constexpr std::size_t kMaxCommandSize = 96;  // MAX_CMD_SIZE, terminator included
constexpr double kTempWindow = 1.0;          // TEMP_WINDOW, TEMP_BED_WINDOW
constexpr double kResidencySeconds = 10;     // TEMP_RESIDENCY_TIME, TEMP_BED_RESIDENCY_TIME
constexpr std::array<double, 4> kMaxFeedrate{300, 300, 5, 25};  // DEFAULT_MAX_FEEDRATE, mm/s
constexpr double kHomingSeconds = 6;
constexpr double kProbeSeconds = 1.5;
constexpr double kBedSize = 220;
constexpr double kProbeMargin = 20;
constexpr int kGridPoints = 3;

SimTime from_seconds(double seconds) {
  return std::chrono::duration_cast<SimTime>(std::chrono::duration<double>(seconds));
}

bool is_eol(char c) { return c == '\n' || c == '\r'; }
bool is_space(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && (is_space(s.front()) || is_eol(s.front()))) s.remove_prefix(1);
  while (!s.empty() && (is_space(s.back()) || is_eol(s.back()))) s.remove_suffix(1);
  return s;
}

// strtol(s, nullptr, 10) as Marlin uses it: leading blanks, a sign, digits; 0 when there are none.
std::int64_t leading_long(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  bool negative = false;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) negative = s[i++] == '-';
  std::int64_t value = 0;
  constexpr std::int64_t limit = std::numeric_limits<std::int64_t>::max() / 10 - 10;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
    if (value < limit) value = value * 10 + (s[i] - '0');
    ++i;
  }
  return negative ? -value : value;
}

std::string format(const char* pattern, double a) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, pattern, a);
  return buffer;
}

std::string fixed2(double value) { return format("%.2f", value); }

// The known commands that need nothing but an `ok` here (settings, fans, messages, units, ...).
bool accepted_without_effect(const GcodeCommand& c) {
  if (c.letter == 'G') return c.number == 21 || c.number == 80;
  if (c.letter == 'T') return c.number == 0;
  if (c.letter != 'M') return false;
  switch (c.number) {
    case 17: case 18: case 84: case 106: case 107: case 108: case 117: case 118: case 201: case 202:
    case 203: case 204: case 205: case 206: case 220: case 221: case 290: case 500: case 501: case 502:
    case 503: case 851: case 900: case 907:
      return true;
    default:
      return false;
  }
}

const char* const kCapabilities[] = {
    "SERIAL_XON_XOFF:0", "BINARY_FILE_TRANSFER:0", "EEPROM:1", "VOLUMETRIC:1", "AUTOREPORT_POS:0",
    "AUTOREPORT_TEMP:1", "PROGRESS:0", "PRINT_JOB:1", "AUTOLEVEL:1", "RUNOUT:0", "Z_PROBE:1",
    "LEVELING_DATA:1", "BUILD_PERCENT:1", "SOFTWARE_POWER:0", "TOGGLE_LIGHTS:0",
    "CASE_LIGHT_BRIGHTNESS:0", "EMERGENCY_PARSER:1", "HOST_ACTION_COMMANDS:1", "PROMPT_SUPPORT:0",
    "SDCARD:0", "REPEAT:0", "SD_WRITE:0", "AUTOREPORT_SD_STATUS:0", "LONG_FILENAME:0",
    "LFN_WRITE:0", "CUSTOM_FIRMWARE_UPLOAD:0", "EXTENDED_M20:0", "THERMAL_PROTECTION:1",
    "MOTION_MODES:0", "ARCS:1", "BABYSTEPPING:1", "CHAMBER_TEMPERATURE:0", "COOLER_TEMPERATURE:0",
    "MEATPACK:0", "CONFIG_EXPORT:0",
};

}  // namespace

SimLineError check_numbered_line(std::string_view line, std::int64_t last_line, std::int64_t* number) {
  while (!line.empty() && line.front() == ' ') line.remove_prefix(1);
  if (line.empty() || line.front() != 'N') return SimLineError::none;
  const bool m110 = line.find("M110") != std::string_view::npos;
  std::size_t n_word = 0;
  if (m110) {
    const auto second = line.find('N', 4);
    if (second != std::string_view::npos) n_word = second;
  }
  const std::int64_t n = leading_long(line.substr(n_word + 1));
  if (n != last_line + 1 && !m110) return SimLineError::line_number;
  const auto star = line.rfind('*');
  if (star == std::string_view::npos) return SimLineError::no_checksum;
  if (leading_long(line.substr(star + 1)) != gcode_checksum(line.substr(0, star))) return SimLineError::checksum;
  if (number != nullptr) *number = n;
  return SimLineError::none;
}

std::string command_of_line(std::string_view line) {
  line = trim(line);
  if (!line.empty() && line.front() == 'N') {
    std::size_t i = 1;
    if (i < line.size() && (line[i] == '-' || line[i] == '+')) ++i;
    while (i < line.size() && line[i] >= '0' && line[i] <= '9') ++i;
    line.remove_prefix(i);
  }
  const auto star = line.rfind('*');
  if (star != std::string_view::npos) line = line.substr(0, star);
  return std::string(trim(line));
}

double sim_bed_height(double x, double y) {
  // A slightly tilted, warped bed on a 3x3 grid over 0..220 mm, bilinear in between: the kind of
  // map a real G29 finds, with values far enough apart that a test can tell the points apart.
  constexpr double grid[3][3] = {{0.12, 0.05, 0.10}, {0.02, -0.03, 0.04}, {-0.08, -0.02, 0.06}};
  const double u = std::clamp(x / kBedSize, 0.0, 1.0) * 2;
  const double v = std::clamp(y / kBedSize, 0.0, 1.0) * 2;
  const int i = std::min(1, static_cast<int>(u));
  const int j = std::min(1, static_cast<int>(v));
  const double fu = u - i, fv = v - j;
  return (1 - fu) * (1 - fv) * grid[j][i] + fu * (1 - fv) * grid[j][i + 1] + (1 - fu) * fv * grid[j + 1][i] +
         fu * fv * grid[j + 1][i + 1];
}

SimPrinter::SimPrinter(SimConfig config)
    : config_(std::move(config)),
      dice_(config_.seed),
      heaters_{SimHeater(sim_hotend_model(), config_.ambient), SimHeater(sim_bed_model(), config_.ambient)} {
  config_.bufsize = std::max(1, config_.bufsize);
  config_.planner_blocks = std::max(2, config_.planner_blocks);
  config_.rx_buffer = std::max<std::size_t>(1, config_.rx_buffer);
  if (!(config_.speed > 0)) config_.speed = 1;
  reboot(SimTime{0});
  boot_until_ = SimTime{0};  // powered on before the simulation starts: ready at once
}

SimTime SimPrinter::wall(double physical_seconds) const {
  return SimTime(static_cast<std::int64_t>(std::llround(physical_seconds / config_.speed * 1e9)));
}

SimTime SimPrinter::byte_time() const {
  return config_.baud > 0 ? SimTime(10'000'000'000LL / config_.baud) : SimTime{0};
}

int SimPrinter::planner_free() const { return config_.planner_blocks - 1 - static_cast<int>(planner_.size()); }

void SimPrinter::receive(std::string_view bytes, SimTime now) {
  if (bytes.empty()) return;
  const SimTime start = std::max(now, in_wire_free_);
  in_wire_free_ = start + byte_time() * static_cast<std::int64_t>(bytes.size());
  in_wire_.push_back({start, std::string(bytes), 0});
}

std::string SimPrinter::take_output(SimTime now) {
  std::string out;
  while (!out_wire_.empty() && out_wire_.front().at <= now) {
    out += out_wire_.front().bytes;
    out_wire_.pop_front();
  }
  return out;
}

SimTime SimPrinter::next_output() const { return out_wire_.empty() ? SimTime::max() : out_wire_.front().at; }

std::vector<std::string> SimPrinter::take_executed() { return std::exchange(executed_, {}); }

bool SimPrinter::take_close_request() { return std::exchange(close_requested_, false); }

void SimPrinter::host_disconnected() {
  host_present_ = false;
  in_wire_.clear();
  out_wire_.clear();
}

void SimPrinter::host_connected(SimTime now) {
  host_present_ = true;
  in_wire_free_ = std::max(in_wire_free_, now);
  out_wire_free_ = std::max(out_wire_free_, now);
}

void SimPrinter::reboot(SimTime now) {
  clock_ = std::max(clock_, now);
  update_heaters(clock_);
  in_wire_.clear();
  rx_.clear();
  line_.clear();
  skip_rest_of_line_ = false;
  emergency_line_.clear();
  ring_.clear();
  steps_.clear();
  executing_ = false;
  step_started_ = false;
  planner_.clear();
  last_line_ = 0;
  position_ = {0, 0, 0, 0};
  feedrate_ = 1500;
  relative_xyz_ = relative_e_ = false;
  for (auto& heater : heaters_) heater.switch_off();
  autoreport_interval_ = SimTime{0};
  halted_ = false;
  hang_forever_ = false;
  hang_until_ = SimTime{0};
  wait_heating_cancelled_ = false;
  progress_percent_ = 0;
  booting_ = true;
  boot_until_ = clock_ + kBootTime;
}

void SimPrinter::emit(std::string line) {
  if (!host_present_) return;
  line.push_back('\n');
  const SimTime start = std::max(clock_, out_wire_free_);
  out_wire_free_ = start + byte_time() * static_cast<std::int64_t>(line.size());
  out_wire_.push_back({out_wire_free_, std::move(line)});
}

std::string SimPrinter::temperature_report() const {
  const SimHeater& h = heaters_[0];
  const SimHeater& b = heaters_[1];
  return " T:" + fixed2(h.temperature()) + " /" + fixed2(h.target()) + " B:" + fixed2(b.temperature()) + " /" +
         fixed2(b.target()) + " @:" + std::to_string(h.power_report()) + " B@:" + std::to_string(b.power_report());
}

void SimPrinter::update_heaters(SimTime t) {
  if (t <= heaters_updated_) return;
  const double seconds = std::chrono::duration<double>(t - heaters_updated_).count() * config_.speed;
  for (auto& heater : heaters_) heater.update(seconds);
  heaters_updated_ = t;
}

SimTime SimPrinter::next_event() const {
  SimTime next = SimTime::max();
  auto consider = [&](SimTime t) { next = std::min(next, std::max(t, clock_ + SimTime{1})); };
  if (const auto arrival = next_arrival_that_matters()) consider(*arrival);
  if (halted_) return next;
  if (booting_) {
    consider(boot_until_);
    return next;
  }
  if (hang_forever_) return next;
  if (hang_until_ > clock_) {
    consider(hang_until_);
    return next;
  }
  if (!planner_.empty()) consider(planner_.front());
  if (executing_) {
    consider(blocked_until());
    consider(busy_next_);
  }
  if (autoreport_interval_ > SimTime{0}) consider(autoreport_next_);
  if (config_.faults.wait_seconds > 0 && !executing_ && ring_.empty()) consider(wait_next_);
  return next;
}

std::optional<SimTime> SimPrinter::next_arrival_that_matters() const {
  // Bytes are taken in bulk at the next wake-up; that changes nothing as long as it happens at each
  // line end (where the firmware and the emergency parser act) and before the UART buffer would
  // fill up while the firmware could still have emptied it.
  const std::size_t room = config_.rx_buffer > rx_.size() ? config_.rx_buffer - rx_.size() : 0;
  std::size_t counted = 0;
  for (const InFlight& f : in_wire_) {
    for (std::size_t i = f.delivered; i < f.bytes.size(); ++i) {
      ++counted;
      if (is_eol(f.bytes[i]) || counted == room) return f.start + byte_time() * static_cast<std::int64_t>(i + 1);
    }
  }
  return std::nullopt;
}

SimTime SimPrinter::blocked_until() const {
  if (steps_.empty()) return clock_;
  const Step& s = steps_.front();
  switch (s.kind) {
    case Step::Kind::move:
    case Step::Kind::sync:
      return planner_.empty() ? clock_ : planner_.front();
    case Step::Kind::dwell:
      return step_started_ ? step_until_ : clock_;
    case Step::Kind::heat_wait: {
      // Poll a few times per physical second, but never more often than every millisecond.
      const SimTime poll = std::max<SimTime>(wall(0.25), 1ms);
      return std::min(clock_ + poll, heat_report_next_);
    }
    default:
      return clock_;
  }
}

void SimPrinter::advance(SimTime now) {
  while (clock_ < now) {
    step(std::min(next_event(), now));
  }
  step(now);
}

void SimPrinter::step(SimTime t) {
  clock_ = std::max(clock_, t);
  update_heaters(clock_);
  while (!planner_.empty() && planner_.front() <= clock_) planner_.pop_front();
  receive_arrived_bytes(clock_);
  if (halted_) return;
  if (booting_) {
    if (clock_ < boot_until_) return;
    booting_ = false;
    emit("start");
    emit("echo:Marlin 2.1.2 (splitprint simulated printer)");
    emit("echo: BUFSIZE:" + std::to_string(config_.bufsize) + " BLOCK_BUFFER_SIZE:" +
         std::to_string(config_.planner_blocks) + " RX_BUFFER_SIZE:" + std::to_string(config_.rx_buffer));
    wait_next_ = clock_ + from_seconds(config_.faults.wait_seconds);
  }
  if (hang_forever_ || clock_ < hang_until_) return;
  // Marlin's loop: take lines while the buffer has room, run the oldest command, repeat. Nothing
  // is read from the UART while a command blocks (planner full, heating, dwell, homing).
  for (;;) {
    if (executing_) {
      if (!run_steps()) break;
      finish_command();
      if (halted_ || booting_ || hang_forever_ || clock_ < hang_until_ || close_requested_) return;
      continue;
    }
    read_serial_commands();
    if (ring_.empty()) break;
    start_next_command();
  }
  periodic_output(clock_);
}

void SimPrinter::receive_arrived_bytes(SimTime t) {
  const SimTime per_byte = byte_time();
  while (!in_wire_.empty()) {
    InFlight& f = in_wire_.front();
    while (f.delivered < f.bytes.size() &&
           f.start + per_byte * static_cast<std::int64_t>(f.delivered + 1) <= t) {
      const char c = f.bytes[f.delivered++];
      if (booting_ || halted_) continue;
      scan_emergency(c);
      if (halted_) continue;
      if (rx_.size() < config_.rx_buffer) rx_.push_back(c);  // a full UART buffer loses the byte
    }
    if (f.delivered < f.bytes.size()) break;
    in_wire_.pop_front();
  }
}

// EMERGENCY_PARSER: M112, M108 and M410 act as their bytes arrive, ahead of the buffered commands.
void SimPrinter::scan_emergency(char c) {
  if (!is_eol(c)) {
    if (emergency_line_.size() < kMaxCommandSize) emergency_line_.push_back(c);
    return;
  }
  std::string line = std::exchange(emergency_line_, {});
  line = line.substr(0, line.find(';'));
  const std::string command = command_of_line(line);
  if (command == "M112") {
    kill("Printer halted. kill() called!");
  } else if (command == "M108") {
    wait_heating_cancelled_ = true;
  } else if (command == "M410") {
    planner_.clear();
  }
}

void SimPrinter::kill(const char* reason) {
  emit(std::string("Error:") + reason);
  for (auto& heater : heaters_) heater.switch_off();
  planner_.clear();
  ring_.clear();
  steps_.clear();
  executing_ = false;
  rx_.clear();
  halted_ = true;
}

void SimPrinter::read_serial_commands() {
  while (static_cast<int>(ring_.size()) < config_.bufsize && !rx_.empty() && !halted_) {
    const char c = rx_.front();
    rx_.pop_front();
    if (is_eol(c)) {
      skip_rest_of_line_ = false;
      if (line_.empty()) continue;
      process_line(std::exchange(line_, {}));
      continue;
    }
    if (skip_rest_of_line_) continue;
    if (c == ';') {
      skip_rest_of_line_ = true;
      continue;
    }
    line_.push_back(c);
    if (line_.size() >= kMaxCommandSize - 1) skip_rest_of_line_ = true;
  }
}

std::string SimPrinter::corrupted(const std::string& line) {
  // Flip one low bit of one byte, keeping the line one line (no line end, no comment start, no
  // blank that strtol would skip), until the result fails Marlin's checks as line noise does.
  for (int attempt = 0; attempt < 32; ++attempt) {
    std::string candidate = line;
    const auto at = dice_.pick(SimFaultKind::corrupt, candidate.size());
    const auto bit = static_cast<char>(1 << dice_.pick(SimFaultKind::corrupt, 4));
    const char flipped = static_cast<char>(candidate[at] ^ bit);
    if (flipped < 0x21 || flipped > 0x7e || flipped == ';') continue;
    candidate[at] = flipped;
    std::int64_t number = 0;
    if (check_numbered_line(candidate, last_line_, &number) != SimLineError::none) return candidate;
  }
  // No single flip broke it: lose the checksum instead.
  return line.substr(0, line.rfind('*'));
}

void SimPrinter::process_line(std::string line) {
  std::string_view view = line;
  while (!view.empty() && view.front() == ' ') view.remove_prefix(1);
  const bool numbered = !view.empty() && view.front() == 'N';
  if (numbered && dice_.roll(SimFaultKind::corrupt, config_.faults.corrupt)) line = corrupted(line);
  std::int64_t number = 0;
  switch (check_numbered_line(line, last_line_, &number)) {
    case SimLineError::line_number:
      return line_error("Line Number is not Last Line Number+1, Last Line: ");
    case SimLineError::checksum:
      return line_error("checksum mismatch, Last Line: ");
    case SimLineError::no_checksum:
      return line_error("No Checksum with line number, Last Line: ");
    case SimLineError::none:
      break;
  }
  Command command{command_of_line(line), std::nullopt};
  if (numbered) {
    // A spurious request refuses an intact line: no Error line and no flush, so the lines behind
    // it meet the line-number check. The firmware stays consistent (it asks for what it lacks).
    if (command.text.find("M110") == std::string::npos &&
        dice_.roll(SimFaultKind::spurious_resend, config_.faults.spurious_resend))
      return request_resend(number);
    last_line_ = number;
    command.number = number;
  }
  if (command.text.empty()) return;
  ring_.push_back(std::move(command));
  wait_next_ = clock_ + from_seconds(config_.faults.wait_seconds);
}

void SimPrinter::line_error(const char* message) {
  emit(std::string("Error:") + message + std::to_string(last_line_));
  rx_.clear();  // as gcode_line_error does: whatever else has arrived is dropped
  line_.clear();
  skip_rest_of_line_ = false;
  request_resend(last_line_ + 1);
}

// flush_and_request_resend: the request, then a plain `ok` (no ADVANCED_OK fields) for the
// refused line.
void SimPrinter::request_resend(std::int64_t line) {
  emit("Resend: " + std::to_string(line));
  emit("ok");
}

void SimPrinter::start_next_command() {
  executing_ = true;
  step_started_ = false;
  busy_next_ = clock_ + kKeepaliveInterval;
  const std::string text = ring_.front().text;
  executed_.push_back(text);
  ++executed_count_;
  steps_.clear();
  if (dice_.roll(SimFaultKind::busy, config_.faults.busy)) {
    steps_.push_back({Step::Kind::dwell, {}, from_seconds(config_.faults.busy_seconds)});
  }
  build_steps(text);
}

void SimPrinter::build_move(const GcodeCommand& c) {
  static constexpr char kAxes[4] = {'X', 'Y', 'Z', 'E'};
  std::array<double, 4> target = position_;
  for (int i = 0; i < 4; ++i) {
    const auto v = c.value(kAxes[i]);
    if (!v) continue;
    const bool relative = i == 3 ? relative_e_ : relative_xyz_;
    target[static_cast<std::size_t>(i)] = relative ? position_[static_cast<std::size_t>(i)] + *v : *v;
  }
  if (const auto f = c.value('F'); f && *f > 0) feedrate_ = *f;
  std::array<double, 4> delta{};
  for (std::size_t i = 0; i < 4; ++i) delta[i] = target[i] - position_[i];
  position_ = target;
  double length = std::sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]);
  if (length < 1e-6) length = std::abs(delta[3]);
  if (length < 1e-6) return;  // Marlin drops moves shorter than a step
  double seconds = length / (feedrate_ / 60.0);
  for (std::size_t i = 0; i < 4; ++i) seconds = std::max(seconds, std::abs(delta[i]) / kMaxFeedrate[i]);
  steps_.push_back({Step::Kind::move, {}, wall(seconds)});
}

void SimPrinter::build_steps(const std::string& text) {
  const auto parsed = parse_gcode_command(text);
  auto ok = [&](std::string suffix = {}) { steps_.push_back({Step::Kind::ok, std::move(suffix)}); };
  auto line = [&](std::string out) { steps_.push_back({Step::Kind::emit, std::move(out)}); };
  auto sync = [&] { steps_.push_back({Step::Kind::sync}); };
  auto dwell = [&](double physical_seconds) { steps_.push_back({Step::Kind::dwell, {}, wall(physical_seconds)}); };
  auto probe_line = [&](double x, double y) {
    dwell(kProbeSeconds);
    line("Bed X: " + format("%.3f", x) + " Y: " + format("%.3f", y) + " Z: " + format("%.3f", sim_bed_height(x, y)));
  };
  if (!parsed) {
    line("echo:Unknown command: \"" + text + "\"");
    return ok();
  }
  const GcodeCommand& c = *parsed;
  auto heat_wait = [&](int heater) {
    const auto s = c.value('S');
    const auto r = c.value('R');
    if (s || r) heaters_[static_cast<std::size_t>(heater)].set_target(std::max(0.0, s ? *s : *r));
    wait_heating_cancelled_ = false;
    residency_left_ = kResidencySeconds;
    heat_checked_ = clock_;
    heat_report_next_ = clock_;
    steps_.push_back({Step::Kind::heat_wait, {}, {}, heater, !s && r});
  };
  if (c.letter == 'G') {
    switch (c.number) {
      case 0: case 1: case 2: case 3:  // arcs run as straight moves to their end point
        build_move(c);
        return ok();
      case 4: {
        sync();
        const double seconds = c.value('S').value_or(0) + c.value('P').value_or(0) / 1000.0;
        dwell(seconds);
        return ok();
      }
      case 28:
        sync();
        dwell(kHomingSeconds);
        position_[0] = position_[1] = position_[2] = 0;
        return ok();
      case 29: {
        sync();
        for (int j = 0; j < kGridPoints; ++j)
          for (int i = 0; i < kGridPoints; ++i) {
            const double step = (kBedSize - 2 * kProbeMargin) / (kGridPoints - 1);
            probe_line(kProbeMargin + i * step, kProbeMargin + j * step);
          }
        line("Bilinear Leveling Grid:");
        line("      0      1      2");
        for (int j = 0; j < kGridPoints; ++j) {
          std::string row = " " + std::to_string(j);
          for (int i = 0; i < kGridPoints; ++i) {
            const double step = (kBedSize - 2 * kProbeMargin) / (kGridPoints - 1);
            row += " " + format("%+.3f", sim_bed_height(kProbeMargin + i * step, kProbeMargin + j * step));
          }
          line(row);
        }
        return ok();
      }
      case 30:
        sync();
        probe_line(c.value('X').value_or(position_[0]), c.value('Y').value_or(position_[1]));
        return ok();
      case 90: relative_xyz_ = false; relative_e_ = false; return ok();
      case 91: relative_xyz_ = true; relative_e_ = true; return ok();
      case 92: {
        static constexpr char kAxes[4] = {'X', 'Y', 'Z', 'E'};
        for (std::size_t i = 0; i < 4; ++i)
          if (const auto v = c.value(kAxes[i])) position_[i] = *v;
        return ok();
      }
      default:
        break;
    }
  } else if (c.letter == 'M') {
    switch (c.number) {
      case 27: line("Not SD printing"); return ok();
      case 73:
        if (const auto p = c.value('P')) progress_percent_ = static_cast<int>(std::clamp(*p, 0.0, 100.0));
        return ok();
      case 82: relative_e_ = false; return ok();
      case 83: relative_e_ = true; return ok();
      case 104:
        if (const auto s = c.value('S')) heaters_[0].set_target(std::max(0.0, *s));
        return ok();
      case 140:
        if (const auto s = c.value('S')) heaters_[1].set_target(std::max(0.0, *s));
        return ok();
      case 109: heat_wait(0); return ok();
      case 190: heat_wait(1); return ok();
      case 105: return ok(temperature_report());
      case 110:
        if (const auto n = c.value('N')) last_line_ = static_cast<std::int64_t>(*n);
        return ok();
      case 112:
        kill("Printer halted. kill() called!");
        return;
      case 114:
        line("X:" + fixed2(position_[0]) + " Y:" + fixed2(position_[1]) + " Z:" + fixed2(position_[2]) + " E:" +
             fixed2(position_[3]) + " Count X:" + std::to_string(std::lround(position_[0] * 80)) + " Y:" +
             std::to_string(std::lround(position_[1] * 80)) + " Z:" + std::to_string(std::lround(position_[2] * 400)));
        return ok();
      case 115:
        line("FIRMWARE_NAME:Marlin 2.1.2 (splitprint simulated printer) SOURCE_CODE_URL:github.com/MarlinFirmware/Marlin "
             "PROTOCOL_VERSION:1.0 MACHINE_TYPE:splitprint sim EXTRUDER_COUNT:1 "
             "UUID:cede2a2f-41a2-4748-9b12-c55c62f367ff");
        for (const char* cap : kCapabilities) line(std::string("Cap:") + cap);
        return ok();
      case 155: {
        const double seconds = std::clamp(c.value('S').value_or(0), 0.0, 60.0);
        autoreport_interval_ = from_seconds(seconds);
        autoreport_next_ = clock_ + autoreport_interval_;
        return ok();
      }
      case 400: sync(); return ok();
      default:
        break;
    }
  }
  if (!accepted_without_effect(c)) line("echo:Unknown command: \"" + text + "\"");
  if (c.letter == 'M' && (c.number == 18 || c.number == 84)) sync();
  ok();
}

bool SimPrinter::heat_wait_done(const Step& s) {
  const SimHeater& heater = heaters_[static_cast<std::size_t>(s.heater)];
  if (wait_heating_cancelled_ || heater.target() <= 0) return true;
  const double elapsed = std::chrono::duration<double>(clock_ - heat_checked_).count() * config_.speed;
  heat_checked_ = clock_;
  const double difference = heater.temperature() - heater.target();
  if (!s.wait_cooling && difference > kTempWindow) return true;  // M109 S waits for heating only
  const bool in_window = std::abs(difference) <= kTempWindow;
  if (in_window) residency_left_ -= elapsed;
  else if (residency_left_ < kResidencySeconds && std::abs(difference) > 3) residency_left_ = kResidencySeconds;  // TEMP_HYSTERESIS
  if (clock_ >= heat_report_next_) {
    const std::string wait = in_window ? std::to_string(static_cast<int>(std::ceil(std::max(0.0, residency_left_)))) : "?";
    emit(temperature_report() + " W:" + wait);
    heat_report_next_ = clock_ + kHeatReportInterval;
  }
  return in_window && residency_left_ <= 0;
}

bool SimPrinter::run_steps() {
  while (!steps_.empty()) {
    Step& s = steps_.front();
    switch (s.kind) {
      case Step::Kind::emit:
        emit(std::move(s.text));
        break;
      case Step::Kind::ok:
        send_ok(s.text);
        break;
      case Step::Kind::move: {
        if (planner_free() <= 0) return false;
        const SimTime start = planner_.empty() ? clock_ : std::max(clock_, planner_.back());
        planner_.push_back(start + s.duration);
        break;
      }
      case Step::Kind::sync:
        if (!planner_.empty()) return false;
        break;
      case Step::Kind::dwell:
        if (!step_started_) {
          step_started_ = true;
          step_until_ = clock_ + s.duration;
        }
        if (clock_ < step_until_) return false;
        step_started_ = false;
        break;
      case Step::Kind::heat_wait:
        if (!heat_wait_done(s)) return false;
        break;
    }
    steps_.pop_front();
  }
  return true;
}

void SimPrinter::send_ok(const std::string& suffix) {
  std::string ok = "ok";
  if (!suffix.empty()) {
    ok += suffix;
  } else if (config_.advanced_ok) {
    if (ring_.front().number) ok += " N" + std::to_string(*ring_.front().number);
    ok += " P" + std::to_string(planner_free()) + " B" +
          std::to_string(config_.bufsize - static_cast<int>(ring_.size()));
  }
  const bool drop = dice_.roll(SimFaultKind::drop_ok, config_.faults.drop_ok);
  const bool twice = dice_.roll(SimFaultKind::dup_ok, config_.faults.dup_ok);
  if (dice_.roll(SimFaultKind::slow, config_.faults.slow))
    out_wire_free_ = std::max(out_wire_free_, clock_ + from_seconds(config_.faults.slow_seconds));
  if (drop) return;
  emit(ok);
  if (twice) emit(ok);
}

void SimPrinter::finish_command() {
  ring_.pop_front();
  executing_ = false;
  wait_next_ = clock_ + from_seconds(config_.faults.wait_seconds);
  fire_scheduled_faults();
}

void SimPrinter::fire_scheduled_faults() {
  const SimFaults& f = config_.faults;
  auto due = [&](const std::vector<SimScheduledFault>& list) -> const SimScheduledFault* {
    for (const auto& fault : list)
      if (fault.after_command == executed_count_) return &fault;
    return nullptr;
  };
  if (const auto* a = due(f.action_at)) emit("//action:" + a->text);
  if (due(f.runaway_at)) {
    emit("Error:Thermal Runaway, system stopped! Heater_ID: 0");
    kill("Printer halted. kill() called!");
    return;
  }
  if (due(f.reset_at)) {
    reboot(clock_);
    return;
  }
  if (const auto* h = due(f.hang_at)) {
    if (h->seconds > 0)
      hang_until_ = clock_ + from_seconds(h->seconds);
    else
      hang_forever_ = true;
  }
  if (due(f.close_at)) {
    close_requested_ = true;
    host_disconnected();
  }
}

void SimPrinter::periodic_output(SimTime t) {
  if (autoreport_interval_ > SimTime{0} && t >= autoreport_next_) {
    emit(temperature_report());
    autoreport_next_ = t + autoreport_interval_;
  }
  if (executing_ && t >= busy_next_) {
    emit("echo:busy: processing");
    busy_next_ = t + kKeepaliveInterval;
  }
  if (config_.faults.wait_seconds > 0 && !executing_ && ring_.empty() && t >= wait_next_) {
    emit("wait");
    wait_next_ = t + from_seconds(config_.faults.wait_seconds);
  }
}

}  // namespace splitprint::printer
