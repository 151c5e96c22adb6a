#pragma once
// Private helpers shared by the mesh readers: failure messages, number parsing, a token stream
// over text, and a bounds-checked byte reader for binary formats.

#include <splitprint/core/mesh.hpp>

#include <array>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace splitprint::core::detail {

// Throws IoError("cannot read FILE: REASON").
[[noreturn]] void read_failure(const std::filesystem::path& file, const std::string& reason);

std::optional<double> parse_double(std::string_view token);
std::optional<long long> parse_integer(std::string_view token);

// Whitespace-separated tokens, with line numbers for messages. Comments (from comment_char to the
// end of the line) are skipped when comment_char is not '\0'.
class TokenStream {
 public:
  TokenStream(std::string_view text, const std::filesystem::path& file, char comment_char = '\0');
  // The next token on any line, or an empty view at the end of the text.
  std::string_view next();
  // The next token on the current line only, or an empty view at its end.
  std::string_view next_on_line();
  void skip_rest_of_line();
  bool at_end();
  std::size_t line() const { return line_; }
  std::size_t remaining_bytes() const { return text_.size() - pos_; }

  // These fail with the line number when the token is missing or not a number.
  double number(std::string_view what);
  long long integer(std::string_view what);
  void expect(std::string_view keyword);
  [[noreturn]] void fail(const std::string& reason) const;

 private:
  void skip_blanks(bool cross_lines);
  std::string_view text_;
  const std::filesystem::path& file_;
  char comment_char_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

// Reads fixed-size little- or big-endian values; every read checks the bytes are there.
class ByteReader {
 public:
  ByteReader(std::string_view bytes, std::size_t offset, const std::filesystem::path& file,
             bool big_endian = false);
  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t position() const { return pos_; }
  void require(std::size_t n, std::string_view what) const;
  std::uint64_t unsigned_value(std::size_t size);  // 1, 2, 4 or 8 bytes
  std::int64_t signed_value(std::size_t size);
  float float32() { return std::bit_cast<float>(static_cast<std::uint32_t>(unsigned_value(4))); }
  double float64() { return std::bit_cast<double>(unsigned_value(8)); }
  void skip(std::size_t n);

 private:
  std::string_view bytes_;
  std::size_t pos_;
  const std::filesystem::path& file_;
  bool big_endian_;
};

// Turns corner positions into shared vertices where they are bit-identical (with -0 equal to +0),
// as STL stores every triangle's corners separately.
class CornerWelder {
 public:
  explicit CornerWelder(TriangleSoup& soup) : soup_(soup) {}
  int vertex(const Vec3& p);

 private:
  struct KeyHash {
    std::size_t operator()(const std::array<std::uint64_t, 3>& k) const;
  };
  TriangleSoup& soup_;
  std::unordered_map<std::array<std::uint64_t, 3>, int, KeyHash> index_;
};

// Appends the polygon's fan triangulation (v0, vi, vi+1) to the soup.
void add_polygon(TriangleSoup& soup, const std::vector<int>& polygon);

// Per-format readers over the whole file content (non-empty).
TriangleSoup read_stl(const std::filesystem::path& file, std::string_view bytes);
TriangleSoup read_obj(const std::filesystem::path& file, std::string_view bytes);
TriangleSoup read_off(const std::filesystem::path& file, std::string_view bytes);
TriangleSoup read_ply(const std::filesystem::path& file, std::string_view bytes);

}  // namespace splitprint::core::detail
