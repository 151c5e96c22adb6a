#pragma once
// The link layer of the Marlin serial protocol, between the job (what to print) and the transport
// (bytes): numbers every line `N<n> ...*<cs>` after `M110 N0`, keeps the last lines for resends,
// keeps several lines in flight within the firmware's receive buffer, pokes a silent firmware with
// M105 and reopens a lost transport. Single-threaded except emergency_stop().

#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/response.hpp>
#include <splitprint/printer/transport.hpp>

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace splitprint::printer {

struct LinkOptions {
  // Commands the firmware's receive buffer holds (Marlin BUFSIZE). 0: learn it from ADVANCED_OK,
  // or keep one line in flight when the firmware does not report it.
  int receive_buffer = 0;
  // No answer for this long (while an answer is due) → poke with M105.
  std::chrono::milliseconds answer_timeout{10000};
  // Instead of answer_timeout after G28, G29, G30, G4, M109, M190, M400, M303, M600, M0/M1.
  std::chrono::milliseconds long_command_timeout{900000};
  int max_pokes = 3;
  // Acted-on resend requests for one line before the job fails as a resend loop.
  int max_resends_per_line = 25;
  // Sent lines kept for resends (must exceed what can be in flight).
  std::size_t history_size = 512;
  // How long to keep trying to reopen a lost transport.
  std::chrono::milliseconds reconnect_timeout{30000};
  // How long connect() waits for the firmware to answer M110 (a board reboots when opened).
  std::chrono::milliseconds connect_timeout{15000};
};

// What the link knows about the firmware.
struct FirmwareInfo {
  bool advanced_ok = false;
  int buffer_capacity = 1;                 // lines the link keeps in flight
  std::string firmware_name;               // the M115 FIRMWARE_NAME line
  std::map<std::string, bool> capabilities;  // M115 Cap: lines
};

// Counters for tests and benchmarks.
struct LinkStatistics {
  std::uint64_t lines_written = 0;  // including resent lines
  std::uint64_t resends_acted = 0;
  std::uint64_t resends_ignored = 0;  // stale or duplicate requests
  std::uint64_t pokes = 0;
  std::uint64_t reconnects = 0;
};

class Link {
 public:
  Link(Transport& transport, LinkOptions options);

  // Opens the transport, resets the line numbers with M110 N0 and reads M115's capabilities.
  Error connect();

  // Queues a command (already stripped) to be numbered and sent; `tag` is reported by on_sent.
  void send(std::string command, std::int64_t tag = -1);

  // Writes what the flow-control window allows, handles what arrives within `wait`, runs the
  // timers. Returns the error that ends the job (halt, reset, timeout, resend loop, lost link).
  Error pump(std::chrono::milliseconds wait);

  // Nothing queued and every sent line answered.
  bool idle() const;
  std::size_t queued() const { return queue_.size(); }
  // Discards queued lines that were not sent yet (pause, cancel); returns the smallest
  // non-negative tag among them.
  std::optional<std::int64_t> drop_queued();

  // Writes M112 at once, past the queue. Safe to call from any thread.
  std::error_code emergency_stop();

  const FirmwareInfo& firmware() const { return firmware_; }
  const LinkStatistics& statistics() const { return stats_; }

  // Called for every response line (after the link handled it).
  std::function<void(const Response&)> on_response;
  // Called when a tagged line is written the first time.
  std::function<void(std::int64_t tag)> on_sent;
  // Called with every line written (">") and read ("<"), for --verbose output.
  std::function<void(std::string_view direction, std::string_view line)> on_traffic;

 private:
  struct SentLine {
    std::int64_t number;
    std::string command;
    std::int64_t tag;
  };
  struct Pending {
    std::string command;
    std::int64_t tag;
  };
  using Clock = std::chrono::steady_clock;
  // A written line whose `ok` is still due. `rewind` counts the rewinds before it was written, so
  // an answer to a line written since the last rewind shows that the firmware is past the old ones.
  struct InFlight {
    std::int64_t number;
    std::uint64_t rewind;
    std::uint64_t sequence;           // counts every write
    Clock::time_point long_deadline;  // set for long commands: the answer may take until then
  };
  // A written M105: its answer (`ok T:...`) is the one plain `ok` that names its line.
  struct Probe {
    std::int64_t number;
    std::uint64_t sequence;
  };

  Error write_line(std::int64_t number, const std::string& command);
  Error write_next();
  bool has_next() const;
  Error handle(const Response& response);
  Error handle_resend(std::int64_t line, ErrorKind cause);
  void handle_ok(const Response& response);
  void handle_probe_answer();
  bool needs_fence() const;
  void answered(std::deque<InFlight>::iterator through);
  void forget_in_flight();
  Error check_timeout();
  Error reconnect();
  Error read_lines(std::chrono::milliseconds wait, std::deque<std::string>& lines);
  Error poke();
  Error wait_for_ok(const std::string& wire, std::chrono::milliseconds timeout, bool& answered);
  std::string port() const { return transport_.name(); }

  Transport& transport_;
  LinkOptions options_;
  FirmwareInfo firmware_;
  LinkStatistics stats_;
  bool connected_ = false;

  std::deque<Pending> queue_;       // not yet numbered
  std::deque<SentLine> history_;    // numbered, newest at the back
  std::int64_t next_number_ = 0;    // number the next new line gets
  std::int64_t resend_cursor_ = 0;  // next history line to write again; == next_number_ when none
  std::int64_t last_written_ = -1;  // highest number written since the last rewind
  std::deque<InFlight> in_flight_;  // written lines whose `ok` has not arrived, in write order
  std::uint64_t writes_ = 0;
  std::deque<Probe> probes_;        // written M105s not answered yet
  std::uint64_t executed_through_ = 0;  // every write up to this sequence number has been executed
  std::uint64_t rewinds_ = 0;
  std::int64_t rewind_line_ = -1;   // the line the last acted-on resend asked for
  // Requests for rewind_line_ that lines written before that rewind may still cause (each such
  // line is either flushed silently or rejected once); cleared by the first answer to a newer line.
  int stale_resends_possible_ = 0;
  ErrorKind last_error_ = ErrorKind::none;  // the Error line right before a Resend says why
  bool rejection_ok_next_ = false;  // a Resend was just read: Marlin follows it with an `ok` of its own
  int max_buffer_free_ = 0;         // largest ADVANCED_OK B seen
  std::map<std::int64_t, int> resend_counts_;
  std::string rx_;

  Clock::time_point last_answer_{};
  Clock::time_point last_write_{};
  int pokes_ = 0;
};

// True for commands that legitimately take long before their `ok` (homing, probing, heating, dwell).
bool is_long_command(std::string_view command);

}  // namespace splitprint::printer
