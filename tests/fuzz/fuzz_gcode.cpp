// libFuzzer target: the G-code a user hands to `splitprint print` or `analyze`. Any bytes must
// give a toolpath or an error, line by line a stripped command or an error quoting it, without
// crashing, hanging, or tripping a sanitizer; a command that parses must survive the wire format
// (numbered and checksummed) unchanged.

#include <splitprint/printer/gcode_line.hpp>
#include <splitprint/printer/toolpath.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sp = splitprint::printer;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::istringstream file{std::string(input)};
  const auto toolpath = sp::parse_toolpath(file, "fuzz.gcode");
  if (toolpath) {
    // Layers by increasing z, each with something extruded, as Toolpath promises.
    for (std::size_t i = 0; i < toolpath->layers.size(); ++i) {
      if (toolpath->layers[i].segments.empty()) std::abort();
      if (i > 0 && !(toolpath->layers[i - 1].z < toolpath->layers[i].z)) std::abort();
    }
  } else if (toolpath.error().message.find("fuzz.gcode") == std::string::npos) {
    std::abort();
  }

  std::size_t start = 0;
  while (start <= input.size()) {
    const std::size_t end = std::min(input.find('\n', start), input.size());
    const std::string_view raw = input.substr(start, end - start);
    start = end + 1;
    const std::string command = sp::strip_gcode_line(raw);
    if (command.empty()) continue;
    const auto parsed = sp::parse_gcode_command(command);
    if (!parsed && parsed.error().message.empty()) std::abort();
    if (command.find('*') != std::string::npos || command.find('\r') != std::string::npos) continue;
    const auto wire = sp::parse_numbered_line(sp::format_numbered_line(41, command));
    if (!wire || !wire->checksum_matches || wire->number != 41 || wire->command != command) std::abort();
  }
  return 0;
}
