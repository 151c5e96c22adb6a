#include <splitprint/printer/response.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>

namespace splitprint::printer {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

bool starts_with_nocase(std::string_view s, std::string_view prefix) {
  if (s.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[i])) != std::tolower(static_cast<unsigned char>(prefix[i])))
      return false;
  return true;
}

bool contains_nocase(std::string_view s, std::string_view needle) {
  if (needle.size() > s.size()) return false;
  for (std::size_t i = 0; i + needle.size() <= s.size(); ++i)
    if (starts_with_nocase(s.substr(i), needle)) return true;
  return false;
}

// A decimal number at the start of s (sign, digits, fraction). Advances s past it.
std::optional<double> take_number(std::string_view& s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  const std::size_t digits_start = i;
  while (i < s.size() && (is_digit(s[i]) || s[i] == '.')) ++i;
  if (i == digits_start) return std::nullopt;
  std::string_view token = s.substr(0, i);
  if (token.front() == '+') token.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end == token.data()) return std::nullopt;
  s.remove_prefix(static_cast<std::size_t>(end - token.data()) + (s.front() == '+' ? 1 : 0));
  return value;
}

// Digits at the start of s as a line number (no sign, bounded); advances s past them.
std::optional<std::int64_t> take_integer(std::string_view& s) {
  std::size_t i = 0;
  while (i < s.size() && is_digit(s[i])) ++i;
  if (i == 0 || i > 18) return std::nullopt;
  std::int64_t value = 0;
  std::from_chars(s.data(), s.data() + i, value);
  s.remove_prefix(i);
  return value;
}

// `LABEL:value [/target]` pairs, e.g. `T:210.0 /210.0 B:60.0 /60.0 @:127 B@:0`. Power (`@`) and
// other non-numeric fields are skipped.
std::vector<TemperatureReading> parse_temperatures(std::string_view s) {
  std::vector<TemperatureReading> out;
  while (!s.empty()) {
    s = trim(s);
    const auto colon = s.find(':');
    if (colon == std::string_view::npos) break;
    const std::string_view label = s.substr(0, colon);
    const auto blank = std::find_if(label.begin(), label.end(), is_blank);
    if (blank != label.end()) {  // a word without a colon: skip it
      s.remove_prefix(static_cast<std::size_t>(blank - label.begin()));
      continue;
    }
    s.remove_prefix(colon + 1);
    const auto value = take_number(s);
    if (!value) continue;
    TemperatureReading reading{std::string(label), *value, std::nullopt};
    std::string_view rest = trim(s);
    if (!rest.empty() && rest.front() == '/') {
      rest.remove_prefix(1);
      rest = trim(rest);
      if (const auto target = take_number(rest)) {
        reading.target = *target;
        s = rest;
      }
    }
    const bool is_sensor = !label.empty() && std::isalpha(static_cast<unsigned char>(label.front())) &&
                           label.find('@') == std::string_view::npos;
    if (is_sensor) out.push_back(std::move(reading));
  }
  return out;
}

bool looks_like_temperature_report(std::string_view s) {
  s = trim(s);
  if (s.size() < 3 || (s[0] != 'T' && s[0] != 'B')) return false;
  std::size_t i = 1;
  while (i < s.size() && is_digit(s[i])) ++i;
  return i + 1 < s.size() && s[i] == ':' && (is_digit(s[i + 1]) || s[i + 1] == '-' || s[i + 1] == '.');
}

std::optional<Position> parse_position(std::string_view s) {
  if (const auto count = s.find("Count"); count != std::string_view::npos) s = s.substr(0, count);
  Position p;
  bool seen[4] = {false, false, false, false};
  for (const auto& reading : parse_temperatures(s)) {
    const std::string& axis = reading.sensor;
    if (axis == "X") p.x = reading.current, seen[0] = true;
    if (axis == "Y") p.y = reading.current, seen[1] = true;
    if (axis == "Z") p.z = reading.current, seen[2] = true;
    if (axis == "E") p.e = reading.current, seen[3] = true;
  }
  if (!(seen[0] && seen[1] && seen[2])) return std::nullopt;
  return p;
}

Response parse_ok(std::string_view rest) {
  Response r;
  r.kind = ResponseKind::ok;
  rest = trim(rest);
  if (looks_like_temperature_report(rest)) {
    r.temperatures = parse_temperatures(rest);
    return r;
  }
  // ADVANCED_OK: `N<line> P<planner> B<buffer>` in any order.
  while (!rest.empty()) {
    const char letter = rest.front();
    rest.remove_prefix(1);
    const auto value = take_integer(rest);
    if (value) {
      if (letter == 'N') r.line = *value;
      if (letter == 'P') r.planner_free = static_cast<int>(std::min<std::int64_t>(*value, 1 << 20));
      if (letter == 'B') r.buffer_free = static_cast<int>(std::min<std::int64_t>(*value, 1 << 20));
    }
    while (!rest.empty() && !is_blank(rest.front())) rest.remove_prefix(1);
    rest = trim(rest);
  }
  return r;
}

Response parse_resend(std::string_view rest) {
  Response r;
  r.kind = ResponseKind::resend;
  rest = trim(rest);
  if (!rest.empty() && (rest.front() == 'N' || rest.front() == 'n')) rest.remove_prefix(1);
  if (const auto n = take_integer(rest)) r.line = *n;
  if (!r.line) r.kind = ResponseKind::other;
  return r;
}

Response parse_error(std::string_view text) {
  Response r;
  r.text = std::string(trim(text));
  if (contains_nocase(text, "halted") || contains_nocase(text, "stopped") || contains_nocase(text, "kill()")) {
    r.kind = ResponseKind::halted;
    return r;
  }
  r.kind = ResponseKind::error;
  if (contains_nocase(text, "checksum mismatch") || contains_nocase(text, "wrong checksum"))
    r.error = ErrorKind::checksum_mismatch;
  else if (contains_nocase(text, "line number is not last line number"))
    r.error = ErrorKind::line_number;
  else if (contains_nocase(text, "no checksum with line number"))
    r.error = ErrorKind::missing_checksum;
  else if (contains_nocase(text, "no line number with checksum"))
    r.error = ErrorKind::missing_line_number;
  else
    r.error = ErrorKind::other;
  const std::string_view marker = "Last Line:";
  for (std::size_t i = 0; i + marker.size() <= text.size(); ++i) {
    if (starts_with_nocase(text.substr(i), marker)) {
      std::string_view after = trim(text.substr(i + marker.size()));
      if (const auto n = take_integer(after)) r.line = *n;
      break;
    }
  }
  return r;
}

Response parse_echo(std::string_view text) {
  Response r;
  text = trim(text);
  r.text = std::string(text);
  if (starts_with_nocase(text, "busy:")) {
    const std::string_view why = text.substr(5);
    r.kind = contains_nocase(why, "paused for") ? ResponseKind::paused_for_user : ResponseKind::busy;
  } else {
    r.kind = ResponseKind::echo;
  }
  return r;
}

}  // namespace

const TemperatureReading* Response::temperature(std::string_view sensor) const {
  for (const auto& t : temperatures)
    if (t.sensor == sensor) return &t;
  return nullptr;
}

Response parse_response(std::string_view raw) {
  const std::string_view line = trim(raw);
  if (line == "ok" || starts_with_nocase(line, "ok ")) return parse_ok(line.substr(2));
  if (starts_with_nocase(line, "Resend:")) return parse_resend(line.substr(7));
  if (starts_with_nocase(line, "rs ")) return parse_resend(line.substr(3));
  if (starts_with_nocase(line, "Error:")) return parse_error(line.substr(6));
  if (starts_with_nocase(line, "!!")) {
    Response r;
    r.kind = ResponseKind::halted;
    r.text = std::string(trim(line.substr(2)));
    return r;
  }
  if (starts_with_nocase(line, "echo:")) return parse_echo(line.substr(5));
  if (starts_with_nocase(line, "busy:")) return parse_echo(line);
  Response r;
  r.text = std::string(line);
  if (line == "wait") {
    r.kind = ResponseKind::wait;
  } else if (line == "start") {
    r.kind = ResponseKind::start;
  } else if (starts_with_nocase(line, "//action:") || starts_with_nocase(line, "// action:")) {
    r.kind = ResponseKind::action;
    r.text = std::string(trim(line.substr(line.find(':') + 1)));
  } else if (starts_with_nocase(line, "Cap:")) {
    r.kind = ResponseKind::capability;
    const std::string_view body = line.substr(4);
    const auto colon = body.rfind(':');
    r.text = std::string(trim(body.substr(0, colon)));
    r.capability_enabled = colon != std::string_view::npos && trim(body.substr(colon + 1)) == "1";
  } else if (starts_with_nocase(line, "FIRMWARE_NAME:")) {
    r.kind = ResponseKind::firmware_info;
  } else if (looks_like_temperature_report(line)) {
    r.kind = ResponseKind::temperature;
    r.temperatures = parse_temperatures(line);
  } else if (starts_with_nocase(line, "X:")) {
    r.position = parse_position(line);
    if (r.position) r.kind = ResponseKind::position;
  }
  return r;
}

}  // namespace splitprint::printer
