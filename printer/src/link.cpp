#include <splitprint/printer/gcode_line.hpp>
#include <splitprint/printer/link.hpp>

#include <algorithm>
#include <thread>

namespace splitprint::printer {
namespace {

using std::chrono::milliseconds;

// Longest response line kept; a longer run without a newline is cut there (never a huge buffer).
constexpr std::size_t max_response_length = 4096;

std::string seconds_text(milliseconds d) {
  const auto tenths = d.count() / 100;
  return std::to_string(tenths / 10) + "." + std::to_string(tenths % 10) + " s";
}

// Extra time a dwell asks for: G4 P<ms> or G4 S<s>.
milliseconds dwell_time(const GcodeCommand& command) {
  if (const auto p = command.value('P')) return milliseconds(static_cast<std::int64_t>(std::max(0.0, *p)));
  if (const auto s = command.value('S')) return milliseconds(static_cast<std::int64_t>(std::max(0.0, *s) * 1000));
  return milliseconds(0);
}

}  // namespace

bool is_long_command(std::string_view command) {
  const auto parsed = parse_gcode_command(command);
  if (!parsed) return false;
  if (parsed->letter == 'G') return parsed->number == 28 || parsed->number == 29 || parsed->number == 30 ||
                                    parsed->number == 4 || parsed->number == 76;
  if (parsed->letter == 'M')
    return parsed->number == 109 || parsed->number == 190 || parsed->number == 191 || parsed->number == 400 ||
           parsed->number == 303 || parsed->number == 600 || parsed->number == 0 || parsed->number == 1;
  return false;
}

Link::Link(Transport& transport, LinkOptions options) : transport_(transport), options_(options) {
  if (options_.receive_buffer > 0) firmware_.buffer_capacity = options_.receive_buffer;
}

void Link::send(std::string command, std::int64_t tag) { queue_.push_back({std::move(command), tag}); }

// Without ADVANCED_OK a lost or duplicated `ok` cannot be told from a real one, so the end of a
// job is fenced with an M105: its `ok T:..` comes after every earlier line has been executed.
bool Link::idle() const {
  return !has_next() && in_flight_.empty() && (firmware_.advanced_ok || executed_through_ == writes_);
}

bool Link::needs_fence() const {
  return !firmware_.advanced_ok && connected_ && !has_next() && executed_through_ != writes_ &&
         (probes_.empty() || probes_.back().sequence != writes_);
}

std::optional<std::int64_t> Link::drop_queued() {
  std::optional<std::int64_t> smallest;
  for (const auto& pending : queue_)
    if (pending.tag >= 0 && (!smallest || pending.tag < *smallest)) smallest = pending.tag;
  queue_.clear();
  return smallest;
}

bool Link::has_next() const { return resend_cursor_ < next_number_ || !queue_.empty(); }

std::error_code Link::emergency_stop() { return transport_.write("M112\n"); }

Error Link::write_line(std::int64_t number, const std::string& command) {
  const std::string wire = format_numbered_line(number, command);
  if (const auto ec = transport_.write(wire + "\n")) {
    if (ec == Errc::link_lost) return reconnect();
    return make_error(Errc::io_error, "cannot write to " + port() + ": " + ec.message());
  }
  if (on_traffic) on_traffic(">", wire);
  const auto now = Clock::now();
  if (in_flight_.empty()) last_answer_ = now;  // an answer is due from now on
  Clock::time_point long_deadline{};
  if (is_long_command(command)) {
    long_deadline = now + options_.long_command_timeout;
    if (const auto parsed = parse_gcode_command(command); parsed && parsed->is('G', 4)) long_deadline += dwell_time(*parsed);
  }
  ++writes_;
  in_flight_.push_back({number, rewinds_, writes_, long_deadline});
  if (command == "M105") probes_.push_back({number, writes_});
  ++stats_.lines_written;
  last_written_ = number;
  last_write_ = now;
  return {};
}

Error Link::write_next() {
  if (resend_cursor_ < next_number_) {
    const SentLine& line = history_[static_cast<std::size_t>(resend_cursor_ - history_.front().number)];
    const std::uint64_t reconnects_before = stats_.reconnects;
    if (auto error = write_line(line.number, line.command)) return error;
    if (stats_.reconnects == reconnects_before) ++resend_cursor_;
    return {};
  }
  Pending& next = queue_.front();
  const std::uint64_t reconnects_before = stats_.reconnects;
  if (auto error = write_line(next_number_, next.command)) return error;
  if (stats_.reconnects != reconnects_before) return {};  // not written: the link was reopened
  history_.push_back({next_number_, std::move(next.command), next.tag});
  const std::int64_t tag = next.tag;
  queue_.pop_front();
  ++next_number_;
  resend_cursor_ = next_number_;
  while (history_.size() > options_.history_size) history_.pop_front();
  resend_counts_.erase(resend_counts_.begin(), resend_counts_.lower_bound(history_.front().number));
  if (tag >= 0 && on_sent) on_sent(tag);
  return {};
}

void Link::answered(std::deque<InFlight>::iterator through) {
  // Answers come in the order the lines arrived, and the lines written since the last rewind
  // arrive after every older one: from here on no old line can cause a resend request.
  if (through->rewind == rewinds_) stale_resends_possible_ = 0;
  in_flight_.erase(in_flight_.begin(), std::next(through));
}

void Link::forget_in_flight() {
  in_flight_.clear();
  probes_.clear();
  stale_resends_possible_ = 0;
  rejection_ok_next_ = false;
}

void Link::handle_probe_answer() {
  // Answers come in order: whatever was written before the M105 has been executed, and lines
  // still counted before it lost their `ok`.
  const Probe probe = probes_.front();
  probes_.pop_front();
  executed_through_ = std::max(executed_through_, probe.sequence);
  const auto after = std::find_if(in_flight_.begin(), in_flight_.end(),
                                  [&](const InFlight& f) { return f.sequence > probe.sequence; });
  if (after != in_flight_.begin()) answered(std::prev(after));
}

void Link::handle_ok(const Response& response) {
  last_answer_ = Clock::now();
  pokes_ = 0;
  if (!response.temperatures.empty() && !probes_.empty()) {
    rejection_ok_next_ = false;
    return handle_probe_answer();
  }
  // Marlin follows each `Resend:` with a plain `ok` (also with ADVANCED_OK) that answers the
  // rejected line: no line was taken, nothing leaves the flight.
  if (std::exchange(rejection_ok_next_, false) && !response.buffer_free) return;
  if (response.buffer_free) {
    firmware_.advanced_ok = true;
    max_buffer_free_ = std::max(max_buffer_free_, *response.buffer_free);
    // Marlin answers while the command still holds its slot, so B is one short of the buffer.
    if (options_.receive_buffer == 0) firmware_.buffer_capacity = max_buffer_free_ + 1;
  }
  if (in_flight_.empty()) return;  // a duplicated `ok`
  if (response.line && response.buffer_free) {
    // ADVANCED_OK names the line: older lines still counted lost their `ok`; a line not in flight
    // (answered already) means a duplicated `ok`.
    const auto it = std::find_if(in_flight_.begin(), in_flight_.end(),
                                 [&](const InFlight& f) { return f.number == *response.line; });
    if (it != in_flight_.end()) answered(it);
    return;
  }
  answered(in_flight_.begin());
}

Error Link::handle_resend(std::int64_t line, ErrorKind cause) {
  last_answer_ = Clock::now();
  rejection_ok_next_ = true;
  if (line > next_number_ || line < 0) {
    ++stats_.resends_ignored;
    return {};
  }
  // After a rewind to N, each line written before it that still reaches the firmware is refused
  // with `Resend: N` (a line-number error: its number is not N). A checksum error is always about
  // the line the firmware expected, so it is never stale.
  const bool from_old_line = line == rewind_line_ && stale_resends_possible_ > 0 &&
                             cause != ErrorKind::checksum_mismatch && cause != ErrorKind::missing_checksum;
  if (from_old_line) {
    --stale_resends_possible_;
    ++stats_.resends_ignored;
    return {};
  }
  if (history_.empty() || line < history_.front().number)
    return make_error(Errc::resend_out_of_history,
                      port() + " asked to resend line " + std::to_string(line) + ", which is no longer kept (oldest is " +
                          (history_.empty() ? std::string("none") : std::to_string(history_.front().number)) + ")");
  if (++resend_counts_[line] > options_.max_resends_per_line)
    return make_error(Errc::resend_loop, port() + " asked for line " + std::to_string(line) + " " +
                                             std::to_string(options_.max_resends_per_line) +
                                             " times; the link is too noisy to continue");
  ++stats_.resends_acted;
  // The firmware took every line before `line` and will refuse every written line from `line` on
  // (silently those its receive-buffer flush dropped): only the older ones still get an `ok`.
  // Any line written so far may still be refused once, with a request for `line`: those from
  // `line` on, and copies of lines the firmware had taken already (after a spurious request).
  stale_resends_possible_ = static_cast<int>(in_flight_.size());
  const auto refused = std::stable_partition(in_flight_.begin(), in_flight_.end(),
                                             [&](const InFlight& f) { return f.number < line; });
  in_flight_.erase(refused, in_flight_.end());
  std::erase_if(probes_, [&](const Probe& p) { return p.number >= line; });
  ++rewinds_;
  rewind_line_ = line;
  resend_cursor_ = line;
  last_written_ = line - 1;
  return {};
}

Error Link::handle(const Response& response) {
  if (response.kind != ResponseKind::ok && response.kind != ResponseKind::resend) rejection_ok_next_ = false;
  switch (response.kind) {
    case ResponseKind::ok:
      handle_ok(response);
      return {};
    case ResponseKind::resend:
      return handle_resend(*response.line, std::exchange(last_error_, ErrorKind::none));
    case ResponseKind::halted:
      return make_error(Errc::printer_halted, port() + ": the printer halted: " + response.text);
    case ResponseKind::start:
      if (connected_)
        return make_error(Errc::printer_reset, port() + ": the printer restarted (it sent \"start\") after line " +
                                                   std::to_string(last_written_) + "; the job stops");
      return {};
    case ResponseKind::error:
      last_error_ = response.error;
      last_answer_ = Clock::now();
      return {};
    case ResponseKind::busy:
    case ResponseKind::paused_for_user:
      last_answer_ = Clock::now();
      return {};
    case ResponseKind::wait:
      // Marlin says `wait` after a second with an empty buffer: whatever is still counted in
      // flight lost its `ok`. Without ADVANCED_OK this is the only sign of it.
      if (!firmware_.advanced_ok && Clock::now() - last_write_ > milliseconds(500)) forget_in_flight();
      return {};
    default:
      return {};
  }
}

Error Link::poke() {
  if (pokes_ >= options_.max_pokes)
    return make_error(Errc::timeout, port() + " did not answer for " + seconds_text(options_.answer_timeout) +
                                         ", also after " + std::to_string(pokes_) + " M105 pokes; the job stops at line " +
                                         std::to_string(last_written_));
  ++pokes_;
  ++stats_.pokes;
  // A long silence means whatever was counted in flight is done or lost; the numbered M105 shows
  // which (a lost line makes the firmware ask for it).
  forget_in_flight();
  queue_.push_front({"M105", -1});
  return write_next();  // a rewind in progress goes first; the M105 follows it
}

Error Link::check_timeout() {
  if (in_flight_.empty()) return {};
  const auto now = Clock::now();
  auto deadline = last_answer_ + options_.answer_timeout;
  for (const InFlight& f : in_flight_) deadline = std::max(deadline, f.long_deadline);
  if (now < deadline) return {};
  last_answer_ = now;
  return poke();
}

Error Link::reconnect() {
  ++stats_.reconnects;
  transport_.close();
  const auto deadline = Clock::now() + options_.reconnect_timeout;
  Error last;
  while (Clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(200));
    last = transport_.open();
    if (!last) {
      // Lines in flight may or may not have arrived: a numbered M105 makes the firmware ask for
      // the first one it missed.
      rx_.clear();
      forget_in_flight();
      last_answer_ = Clock::now();
      queue_.push_front({"M105", -1});
      return {};
    }
  }
  return make_error(Errc::link_lost, "lost the link to " + port() + " and could not reopen it within " +
                                         seconds_text(options_.reconnect_timeout) + ": " + last.message);
}

Error Link::read_lines(milliseconds wait, std::deque<std::string>& lines) {
  if (const auto ec = transport_.read(rx_, wait)) {
    if (ec == Errc::link_lost) return reconnect();
    return make_error(Errc::io_error, "cannot read from " + port() + ": " + ec.message());
  }
  std::size_t start = 0;
  while (true) {
    const auto newline = rx_.find('\n', start);
    if (newline == std::string::npos) break;
    std::string line = rx_.substr(start, newline - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) lines.push_back(std::move(line));
    start = newline + 1;
  }
  rx_.erase(0, start);
  if (rx_.size() > max_response_length) {
    lines.push_back(rx_.substr(0, max_response_length));
    rx_.clear();
  }
  return {};
}

Error Link::pump(milliseconds wait) {
  const auto fill_window = [&]() -> Error {
    while (static_cast<int>(in_flight_.size()) < firmware_.buffer_capacity) {
      if (needs_fence()) queue_.push_back({"M105", -1});
      if (!has_next()) break;
      if (auto error = write_next()) return error;
    }
    return {};
  };
  if (auto error = fill_window()) return error;
  std::deque<std::string> lines;
  if (auto error = read_lines(wait, lines)) return error;
  for (const auto& line : lines) {
    if (on_traffic) on_traffic("<", line);
    const Response response = parse_response(line);
    if (auto error = handle(response)) return error;
    if (on_response) on_response(response);
    if (auto error = fill_window()) return error;
  }
  return check_timeout();
}

Error Link::wait_for_ok(const std::string& wire, milliseconds timeout, bool& answered) {
  answered = false;
  if (const auto ec = transport_.write(wire + "\n"))
    return make_error(Errc::io_error, "cannot write to " + port() + ": " + ec.message());
  if (on_traffic) on_traffic(">", wire);
  bool rejected = false;
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    std::deque<std::string> lines;
    if (const auto ec = transport_.read(rx_, milliseconds(50)))
      return make_error(Errc::link_lost, "lost the link to " + port() + " while connecting");
    if (auto error = read_lines(milliseconds(0), lines)) return error;
    for (const auto& line : lines) {
      if (on_traffic) on_traffic("<", line);
      const Response response = parse_response(line);
      if (response.kind == ResponseKind::halted)
        return make_error(Errc::printer_halted, port() + ": the printer is halted: " + response.text);
      if (response.kind == ResponseKind::capability) firmware_.capabilities[response.text] = response.capability_enabled;
      if (response.kind == ResponseKind::firmware_info) firmware_.firmware_name = response.text;
      if (response.kind == ResponseKind::resend || response.kind == ResponseKind::error) rejected = true;
      if (on_response) on_response(response);
      if (response.kind == ResponseKind::ok) {
        if (response.buffer_free) handle_ok(response);
        answered = !rejected;
        return {};
      }
    }
  }
  return {};
}

Error Link::connect() {
  if (auto error = transport_.open()) return error;
  rx_.clear();
  // M115 goes unnumbered so that its fate cannot leave the line numbers out of step; M110 N0 is
  // exempt from the line-number check, so repeating it until a clean `ok` is always safe.
  bool answered = false;
  for (int attempt = 0; attempt < 2 && !answered; ++attempt)
    if (auto error = wait_for_ok("M115", milliseconds(1500), answered)) return error;
  const auto deadline = Clock::now() + options_.connect_timeout;
  answered = false;
  while (!answered) {
    if (Clock::now() >= deadline)
      return make_error(Errc::timeout, port() + " did not answer M110 within " + seconds_text(options_.connect_timeout) +
                                           " (is it a printer, at this baud rate?)");
    if (auto error = wait_for_ok(format_numbered_line(0, "M110 N0"), milliseconds(1000), answered)) return error;
  }
  history_.assign({SentLine{0, "M110 N0", -1}});
  next_number_ = 1;
  resend_cursor_ = next_number_;
  last_written_ = 0;
  forget_in_flight();
  connected_ = true;
  return {};
}

}  // namespace splitprint::printer
