#include <splitprint/printer/sim_faults.hpp>

#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>

namespace splitprint::printer {
namespace {

Error bad_item(std::string_view item, std::string_view reason) {
  return Error{std::make_error_code(std::errc::invalid_argument),
               "bad --faults item \"" + std::string(item) + "\": " + std::string(reason)};
}

std::optional<double> parse_double(std::string_view text) {
  double value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::size_t> parse_count(std::string_view text) {
  std::size_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value == 0) return std::nullopt;
  return value;
}

// Splits `a:b` into a and b (b empty when there is no colon).
std::pair<std::string_view, std::string_view> split_colon(std::string_view value) {
  const auto colon = value.find(':');
  if (colon == std::string_view::npos) return {value, {}};
  return {value.substr(0, colon), value.substr(colon + 1)};
}

// `P` or `P:SECONDS`.
std::optional<Error> parse_rate(std::string_view item, std::string_view value, double& rate, double* seconds) {
  const auto [p, s] = split_colon(value);
  const auto probability = parse_double(p);
  if (!probability || *probability < 0 || *probability > 1) return bad_item(item, "the rate must be a number from 0 to 1");
  rate = *probability;
  if (s.empty()) return std::nullopt;
  if (seconds == nullptr) return bad_item(item, "this fault takes no duration");
  const auto duration = parse_double(s);
  if (!duration || *duration < 0 || *duration > 3600) return bad_item(item, "the duration must be 0 to 3600 seconds");
  *seconds = *duration;
  return std::nullopt;
}

enum class Extra { none, seconds, text };

// `N`, `N:SECONDS` or `N:TEXT`.
std::optional<Error> parse_schedule(std::string_view item, std::string_view value, Extra extra,
                                    std::vector<SimScheduledFault>& out) {
  const auto [n, rest] = split_colon(value);
  const auto count = parse_count(n);
  if (!count) return bad_item(item, "the schedule must be a command count of 1 or more");
  SimScheduledFault fault;
  fault.after_command = *count;
  if (!rest.empty()) {
    if (extra == Extra::none) return bad_item(item, "this fault takes only a command count");
    if (extra == Extra::seconds) {
      const auto duration = parse_double(rest);
      if (!duration || *duration < 0 || *duration > 3600) return bad_item(item, "the duration must be 0 to 3600 seconds");
      fault.seconds = *duration;
    } else {
      for (const char c : rest)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ' '))
          return bad_item(item, "the action name may hold letters, digits, '_' and spaces only");
      fault.text = std::string(rest);
    }
  } else if (extra == Extra::text) {
    return bad_item(item, "give the action after a colon, as in action-at=100:pause");
  }
  out.push_back(std::move(fault));
  return std::nullopt;
}

std::uint64_t mix(std::uint64_t x) {
  // SplitMix64's finaliser: decorrelates the per-kind seeds derived from one user seed.
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace

bool SimFaults::any() const {
  return corrupt > 0 || drop_ok > 0 || dup_ok > 0 || spurious_resend > 0 || busy > 0 || slow > 0 ||
         wait_seconds > 0 || !reset_at.empty() || !close_at.empty() || !hang_at.empty() ||
         !runaway_at.empty() || !action_at.empty();
}

Result<SimFaults> parse_sim_faults(std::string_view spec) {
  SimFaults faults;
  while (!spec.empty()) {
    const auto comma = spec.find(',');
    const std::string_view item = spec.substr(0, comma);
    spec = comma == std::string_view::npos ? std::string_view{} : spec.substr(comma + 1);
    if (item.empty()) continue;
    const auto equals = item.find('=');
    if (equals == std::string_view::npos) return bad_item(item, "expected name=value");
    const std::string_view name = item.substr(0, equals);
    const std::string_view value = item.substr(equals + 1);
    std::optional<Error> error;
    if (name == "corrupt") error = parse_rate(item, value, faults.corrupt, nullptr);
    else if (name == "drop-ok") error = parse_rate(item, value, faults.drop_ok, nullptr);
    else if (name == "dup-ok") error = parse_rate(item, value, faults.dup_ok, nullptr);
    else if (name == "spurious-resend") error = parse_rate(item, value, faults.spurious_resend, nullptr);
    else if (name == "busy") error = parse_rate(item, value, faults.busy, &faults.busy_seconds);
    else if (name == "slow") error = parse_rate(item, value, faults.slow, &faults.slow_seconds);
    else if (name == "wait") {
      const auto seconds = parse_double(value);
      if (!seconds || *seconds <= 0 || *seconds > 3600) error = bad_item(item, "the idle time must be above 0 and at most 3600 seconds");
      else faults.wait_seconds = *seconds;
    }
    else if (name == "reset-at") error = parse_schedule(item, value, Extra::none, faults.reset_at);
    else if (name == "close-at") error = parse_schedule(item, value, Extra::none, faults.close_at);
    else if (name == "hang-at") error = parse_schedule(item, value, Extra::seconds, faults.hang_at);
    else if (name == "runaway-at") error = parse_schedule(item, value, Extra::none, faults.runaway_at);
    else if (name == "action-at") error = parse_schedule(item, value, Extra::text, faults.action_at);
    else error = bad_item(item, "unknown fault (see splitprint sim --help)");
    if (error) return *error;
  }
  return faults;
}

std::string sim_faults_help() {
  return "Faults: comma-separated name=value items; rates are probabilities from 0 to 1, schedules\n"
         "count executed commands (host commands included) from 1; schedule items may repeat.\n"
         "  corrupt=P          a numbered line arrives with one byte flipped (checksum or line-number\n"
         "                     error, Resend)\n"
         "  drop-ok=P          an `ok` is lost\n"
         "  dup-ok=P           an `ok` arrives twice\n"
         "  spurious-resend=P  an intact line N refused with only `Resend: N` and `ok`\n"
         "  busy=P[:S]         before a command, the firmware stalls S seconds (default 3) sending\n"
         "                     `echo:busy: processing`\n"
         "  slow=P[:S]         an `ok` (and what follows it) is held back S seconds (default 1.5)\n"
         "  wait=S             `wait` after S seconds idle with an empty buffer\n"
         "  reset-at=N         the firmware restarts after command N and sends `start`\n"
         "  close-at=N         the link closes after command N; a new pty replaces it behind --link\n"
         "  hang-at=N[:S]      the firmware stops answering after command N (for S seconds; default\n"
         "                     for good)\n"
         "  runaway-at=N       thermal runaway after command N: error, then halted\n"
         "  action-at=N:NAME   `//action:NAME` after command N (pause, resume, cancel, ...)\n"
         "Example: corrupt=0.01,drop-ok=0.005,dup-ok=0.005,busy=0.01:2,reset-at=5000\n";
}

SimFaultDice::SimFaultDice(std::uint64_t seed) {
  for (std::size_t i = 0; i < streams_.size(); ++i) streams_[i].seed(mix(seed * streams_.size() + i));
}

bool SimFaultDice::roll(SimFaultKind kind, double probability) {
  if (probability <= 0) return false;
  // 53 random bits as a fraction in [0, 1): the same on every platform, unlike the distributions.
  const double u = static_cast<double>(streams_[static_cast<std::size_t>(kind)]() >> 11) * 0x1.0p-53;
  return u < probability;
}

std::uint64_t SimFaultDice::pick(SimFaultKind kind, std::uint64_t bound) {
  return streams_[static_cast<std::size_t>(kind)]() % bound;
}

}  // namespace splitprint::printer
