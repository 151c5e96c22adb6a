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

bool Link::idle() const { return !has_next() && in_flight_ == 0 && stale_answers_ == 0; }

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
  if (in_flight_ == 0 && stale_answers_ == 0) last_answer_ = now;  // an answer is due from now on
  ++in_flight_;
  ++stats_.lines_written;
  last_written_ = number;
  last_write_ = now;
  if (is_long_command(command)) {
    auto deadline = now + options_.long_command_timeout;
    if (const auto parsed = parse_gcode_command(command); parsed && parsed->is('G', 4)) deadline += dwell_time(*parsed);
    long_deadline_ = std::max(long_deadline_, deadline);
    oks_until_long_done_ = in_flight_;  // answers are in order: the long line's is the in_flight_-th
  }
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

void Link::handle_ok(const Response& response) {
  in_flight_ = std::max(0, in_flight_ - 1);
  stale_answers_ = std::max(0, stale_answers_ - 1);
  if (oks_until_long_done_ > 0 && --oks_until_long_done_ == 0) long_deadline_ = {};
  last_answer_ = Clock::now();
  pokes_ = 0;
  if (!response.buffer_free) return;
  firmware_.advanced_ok = true;
  max_buffer_free_ = std::max(max_buffer_free_, *response.buffer_free);
  if (options_.receive_buffer == 0) firmware_.buffer_capacity = std::max(1, max_buffer_free_);
  // ADVANCED_OK says which line arrived last and how many commands wait in the buffer: what can
  // still be answered. Fewer than counted means an `ok` was lost; trust the firmware.
  if (response.line && *response.line <= last_written_ && stale_answers_ == 0) {
    const auto due = (last_written_ - *response.line) + (max_buffer_free_ - *response.buffer_free);
    in_flight_ = static_cast<int>(std::min<std::int64_t>(in_flight_, std::max<std::int64_t>(0, due)));
  }
}

Error Link::handle_resend(std::int64_t line) {
  last_answer_ = Clock::now();
  // Every line written before the last rewind that the firmware rejects asks again for the same
  // line: those requests are stale until the answers due before the rewind have arrived.
  if (stale_answers_ > 0 || line > next_number_ || line < 0) {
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
  stale_answers_ = in_flight_;
  resend_cursor_ = line;
  last_written_ = line - 1;
  return {};
}

Error Link::handle(const Response& response) {
  switch (response.kind) {
    case ResponseKind::ok:
      handle_ok(response);
      return {};
    case ResponseKind::resend:
      return handle_resend(*response.line);
    case ResponseKind::halted:
      return make_error(Errc::printer_halted, port() + ": the printer halted: " + response.text);
    case ResponseKind::start:
      if (connected_)
        return make_error(Errc::printer_reset, port() + ": the printer restarted (it sent \"start\") after line " +
                                                   std::to_string(last_written_) + "; the job stops");
      return {};
    case ResponseKind::error:
    case ResponseKind::busy:
    case ResponseKind::paused_for_user:
      last_answer_ = Clock::now();
      return {};
    case ResponseKind::wait:
      // Marlin says `wait` after a second with an empty buffer: whatever is still counted in
      // flight lost its `ok`. Without ADVANCED_OK this is the only sign of it.
      if (!firmware_.advanced_ok && Clock::now() - last_write_ > milliseconds(500)) {
        in_flight_ = 0;
        stale_answers_ = 0;
      }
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
  in_flight_ = 0;
  stale_answers_ = 0;
  queue_.push_front({"M105", -1});
  return write_next();  // a rewind in progress goes first; the M105 follows it
}

Error Link::check_timeout() {
  if (in_flight_ == 0 && stale_answers_ == 0) return {};
  const auto now = Clock::now();
  const auto deadline = std::max(last_answer_ + options_.answer_timeout, long_deadline_);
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
      in_flight_ = 0;
      stale_answers_ = 0;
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
    while (in_flight_ < firmware_.buffer_capacity && has_next())
      if (auto error = write_next()) return error;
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
  in_flight_ = 0;
  connected_ = true;
  return {};
}

}  // namespace splitprint::printer
