// libFuzzer target: parse_response must accept any bytes without crashing, hanging or tripping a
// sanitizer, and what it returns must be self-consistent.

#include <splitprint/printer/response.hpp>

#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sp = splitprint::printer;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const sp::Response r = sp::parse_response(input);
  if (r.kind == sp::ResponseKind::resend && !r.line) std::abort();
  if (r.kind == sp::ResponseKind::position && !r.position) std::abort();
  if (r.is_advanced_ok() && *r.buffer_free < 0) std::abort();
  if (r.line && *r.line < 0) std::abort();
  return 0;
}
