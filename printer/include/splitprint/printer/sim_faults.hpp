#pragma once
// Faults the simulated printer injects, each with a rate or a schedule, and the seeded dice that
// decide them. Each fault kind draws from its own random stream, so enabling one fault does not move
// the decisions of another.

#include <splitprint/printer/errors.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace splitprint::printer {

// A fault that fires after the n-th executed command (counted from 1, host commands included).
struct SimScheduledFault {
  std::size_t after_command = 0;
  double seconds = 0;     // hang: how long (0: for good)
  std::string text;       // action: the host action name (pause, resume, cancel, ...)
};

struct SimFaults {
  double corrupt = 0;          // per numbered line received: one byte flipped before the checks
  double drop_ok = 0;          // per `ok`: not sent
  double dup_ok = 0;           // per `ok`: sent twice
  double spurious_resend = 0;  // per intact numbered line: refused with `Resend:` + `ok`, no Error line
  double busy = 0;             // per command executed: the firmware stalls first, sending busy messages
  double busy_seconds = 3;
  double slow = 0;             // per `ok`: the answer (and what follows) is held back
  double slow_seconds = 1.5;
  double wait_seconds = 0;     // when idle with an empty buffer this long, send `wait` (0: never)
  std::vector<SimScheduledFault> reset_at;    // the firmware restarts and sends `start`
  std::vector<SimScheduledFault> close_at;    // the link closes; a new pty takes over the link path
  std::vector<SimScheduledFault> hang_at;     // the firmware stops answering (for seconds, or for good)
  std::vector<SimScheduledFault> runaway_at;  // thermal runaway: error, then halted
  std::vector<SimScheduledFault> action_at;   // a `//action:<text>` line to the host

  bool any() const;
};

// Parses `name=value,...` as documented by sim_faults_help(). Fails naming the bad item.
Result<SimFaults> parse_sim_faults(std::string_view spec);

// The --faults syntax, for the command's help.
std::string sim_faults_help();

enum class SimFaultKind { corrupt, drop_ok, dup_ok, spurious_resend, busy, slow };

class SimFaultDice {
 public:
  explicit SimFaultDice(std::uint64_t seed);
  // True with the given probability; draws nothing when the probability is 0.
  bool roll(SimFaultKind kind, double probability);
  // A uniform integer in [0, bound) from the kind's stream (bound > 0).
  std::uint64_t pick(SimFaultKind kind, std::uint64_t bound);

 private:
  std::array<std::mt19937_64, 6> streams_;
};

}  // namespace splitprint::printer
