#pragma once
// One G-code line: comments and whitespace stripped, the Marlin XOR checksum, the numbered form
// `N<n> <command>*<checksum>` sent over the wire, and a command split into its code and words.

#include <splitprint/printer/errors.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace splitprint::printer {

// The command text of a raw file line: `;` comments and `( )` comments removed, runs of blanks
// collapsed to one space, leading/trailing blanks trimmed. Empty when nothing executable is left.
// Text-argument commands (M117, M118, M23, ...) keep their text as written, parentheses included.
std::string strip_gcode_line(std::string_view raw);

// XOR of every byte, as Marlin computes it over everything before the `*`.
std::uint8_t gcode_checksum(std::string_view text);

// `N<number> <command>*<checksum>`, without a line ending.
std::string format_numbered_line(std::int64_t number, std::string_view command);

// A line as the firmware receives it, split into its optional line number, its command and its
// optional checksum.
struct NumberedLine {
  std::optional<std::int64_t> number;   // the N word, when the line starts with one
  std::string command;                  // the text between the N word and the `*`, trimmed
  std::optional<std::uint8_t> checksum; // the value after `*`, when present
  bool checksum_matches = false;        // checksum present and equal to the XOR before the `*`
};

// Splits a received line. Fails (quoting the line) on a malformed N word or checksum.
Result<NumberedLine> parse_numbered_line(std::string_view line);

// One parameter word: a letter and its value, absent as in `G28 X`.
struct GcodeWord {
  char letter = 0;
  std::optional<double> value;
};

// A command split into its code (`G1`, `M104`, `T0`, `G29.1`) and its parameter words, or, for
// the text-argument commands, the text.
struct GcodeCommand {
  char letter = 0;                 // G, M or T
  int number = 0;                  // 1 in G1
  std::optional<int> subcode;      // 1 in G29.1
  std::vector<GcodeWord> words;    // in order of appearance
  std::string text;                // the argument of M117/M118/M23/...; empty otherwise

  std::string code() const;        // "G1", "G29.1"
  bool is(char code_letter, int code_number) const { return letter == code_letter && number == code_number; }
  bool has(char word_letter) const;
  std::optional<double> value(char word_letter) const;  // absent when missing or valueless
};

// Parses a stripped command (as strip_gcode_line returns it). Fails, quoting the line, when it does
// not start with a G, M or T code or a word is not a letter with an optional number.
Result<GcodeCommand> parse_gcode_command(std::string_view command);

// True for commands whose argument is free text rather than words (M117 Hello, M23 file.gco).
bool is_text_argument_command(char letter, int number);

}  // namespace splitprint::printer
