#include <splitprint/printer/gcode_line.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>

namespace splitprint::printer {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
bool is_letter(char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
char upper(char c) { return static_cast<char>(std::toupper(static_cast<unsigned char>(c))); }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

Error malformed(std::string_view line, std::string_view reason) {
  return make_error(Errc::malformed_gcode, "malformed G-code line \"" + std::string(line) + "\": " + std::string(reason));
}

// Reads the leading digits of s as an integer; nullopt when there are none or they overflow.
template <class Int>
std::optional<Int> leading_integer(std::string_view s, std::size_t& used) {
  used = 0;
  while (used < s.size() && is_digit(s[used])) ++used;
  if (used == 0) return std::nullopt;
  Int value{};
  const auto [end, ec] = std::from_chars(s.data(), s.data() + used, value);
  if (ec != std::errc() || end != s.data() + used) return std::nullopt;
  return value;
}

// A code at the start of s: letter, digits, optional `.digits`. Returns the characters it used,
// 0 when s does not start with a code.
std::size_t scan_code(std::string_view s, GcodeCommand& out) {
  if (s.empty() || !is_letter(s[0])) return 0;
  std::size_t used = 0;
  const auto number = leading_integer<int>(s.substr(1), used);
  if (!number) return 0;
  out.letter = upper(s[0]);
  out.number = *number;
  std::size_t end = 1 + used;
  if (end + 1 < s.size() && s[end] == '.' && is_digit(s[end + 1])) {
    std::size_t sub_used = 0;
    const auto sub = leading_integer<int>(s.substr(end + 1), sub_used);
    if (!sub) return 0;
    out.subcode = *sub;
    end += 1 + sub_used;
  }
  return end;
}

// Removes `( )` comments (an unclosed one runs to the end) and collapses blanks.
std::string drop_paren_comments_and_collapse(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  bool in_comment = false;
  for (const char c : s) {
    if (in_comment) {
      in_comment = c != ')';
    } else if (c == '(') {
      in_comment = true;
    } else if (is_blank(c)) {
      if (!out.empty() && out.back() != ' ') out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  if (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

// A number word value: optional sign, digits, optional fraction; at least one digit.
std::size_t scan_number(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  std::size_t digits = 0;
  while (i < s.size() && is_digit(s[i])) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && is_digit(s[i])) ++i, ++digits;
  }
  return digits == 0 ? 0 : i;
}

std::optional<double> number_value(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

}  // namespace

bool is_text_argument_command(char letter, int number) {
  if (upper(letter) != 'M') return false;
  switch (number) {
    case 16: case 23: case 28: case 30: case 32: case 33: case 117: case 118: case 928:
      return true;
    default:
      return false;
  }
}

std::string strip_gcode_line(std::string_view raw) {
  const auto semicolon = raw.find(';');
  const std::string_view code_part = trim(raw.substr(0, semicolon));
  GcodeCommand code;
  const std::size_t code_length = scan_code(code_part, code);
  if (code_length > 0 && is_text_argument_command(code.letter, code.number)) {
    const std::string_view text = trim(code_part.substr(code_length));
    std::string out(code_part.substr(0, code_length));
    if (!text.empty()) out.append(" ").append(text);
    return out;
  }
  return drop_paren_comments_and_collapse(code_part);
}

std::uint8_t gcode_checksum(std::string_view text) {
  std::uint8_t sum = 0;
  for (const char c : text) sum ^= static_cast<std::uint8_t>(c);
  return sum;
}

std::string format_numbered_line(std::int64_t number, std::string_view command) {
  // Appended piece by piece: `"N" + std::to_string(...)` trips GCC 12's -Wrestrict at -O3.
  std::string line(1, 'N');
  line.append(std::to_string(number)).append(1, ' ').append(command);
  const unsigned checksum = gcode_checksum(line);
  line.append("*").append(std::to_string(checksum));
  return line;
}

Result<NumberedLine> parse_numbered_line(std::string_view line) {
  const std::string_view text = trim(line);
  NumberedLine out;
  std::string_view body = text;
  const auto star = text.rfind('*');
  if (star != std::string_view::npos) {
    const std::string_view digits = trim(text.substr(star + 1));
    std::size_t used = 0;
    const auto value = leading_integer<unsigned>(digits, used);
    if (!value || used != digits.size() || *value > 255)
      return malformed(line, "the checksum after '*' is not a number from 0 to 255");
    out.checksum = static_cast<std::uint8_t>(*value);
    out.checksum_matches = gcode_checksum(text.substr(0, star)) == *out.checksum;
    body = text.substr(0, star);
  }
  if (!body.empty() && upper(body.front()) == 'N') {
    std::size_t used = 0;
    const bool negative = body.size() > 1 && body[1] == '-';
    const auto value = leading_integer<std::int64_t>(body.substr(negative ? 2 : 1), used);
    if (!value) return malformed(line, "the N word has no line number");
    out.number = negative ? -*value : *value;
    body.remove_prefix((negative ? 2 : 1) + used);
  }
  out.command = std::string(trim(body));
  return out;
}

std::string GcodeCommand::code() const {
  std::string out(1, letter);
  out += std::to_string(number);
  if (subcode) out.append(1, '.').append(std::to_string(*subcode));
  return out;
}

bool GcodeCommand::has(char word_letter) const {
  const char wanted = upper(word_letter);
  return std::any_of(words.begin(), words.end(), [&](const GcodeWord& w) { return w.letter == wanted; });
}

std::optional<double> GcodeCommand::value(char word_letter) const {
  const char wanted = upper(word_letter);
  for (const auto& w : words)
    if (w.letter == wanted) return w.value;
  return std::nullopt;
}

Result<GcodeCommand> parse_gcode_command(std::string_view command) {
  const std::string_view text = trim(command);
  if (text.empty()) return malformed(command, "there is no command");
  GcodeCommand out;
  const std::size_t code_length = scan_code(text, out);
  if (code_length == 0 || (out.letter != 'G' && out.letter != 'M' && out.letter != 'T'))
    return malformed(command, "it does not start with a code such as G1, M104 or T0");
  std::string_view rest = text.substr(code_length);
  if (is_text_argument_command(out.letter, out.number)) {
    out.text = std::string(trim(rest));
    return out;
  }
  while (true) {
    rest = trim(rest);
    if (rest.empty()) break;
    if (!is_letter(rest.front()))
      return malformed(command, std::string(1, '\'').append(1, rest.front()).append("' where a parameter letter was expected"));
    GcodeWord word{upper(rest.front()), std::nullopt};
    rest.remove_prefix(1);
    const std::size_t number_length = scan_number(rest);
    if (number_length > 0) {
      word.value = number_value(rest.substr(0, number_length));
      if (!word.value) return malformed(command, std::string("the value of ") + word.letter + " is not a number");
      rest.remove_prefix(number_length);
    }
    if (!rest.empty() && !is_blank(rest.front()) && !is_letter(rest.front()))
      return malformed(command, std::string("the value of ") + word.letter + " is not a number");
    out.words.push_back(word);
  }
  return out;
}

}  // namespace splitprint::printer
