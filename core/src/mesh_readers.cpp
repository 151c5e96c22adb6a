#include "mesh_readers.hpp"

#include <splitprint/core/errors.hpp>

#include <charconv>
#include <cstdlib>

namespace splitprint::core::detail {

void read_failure(const std::filesystem::path& file, const std::string& reason) {
  throw IoError("cannot read " + file.string() + ": " + reason);
}

namespace {
bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
bool is_space(char c) { return is_blank(c) || c == '\n'; }

// from_chars accepts neither a leading '+' nor trailing junk; files have the former, and the
// latter must be rejected as garbage.
std::string_view without_plus(std::string_view token) {
  if (token.size() > 1 && token.front() == '+') token.remove_prefix(1);
  return token;
}
}  // namespace

std::optional<double> parse_double(std::string_view token) {
  token = without_plus(token);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  // Out-of-range values (1e999) come back as result_out_of_range; they are not finite coordinates
  // but they are numbers, so validation reports them rather than the reader.
  if (ec == std::errc::result_out_of_range && end == token.data() + token.size())
    return std::strtod(std::string(token).c_str(), nullptr);  // ±HUGE_VAL, or an underflow
  if (ec != std::errc() || end != token.data() + token.size() || token.empty()) return std::nullopt;
  return value;
}

std::optional<long long> parse_integer(std::string_view token) {
  token = without_plus(token);
  long long value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size() || token.empty()) return std::nullopt;
  return value;
}

TokenStream::TokenStream(std::string_view text, const std::filesystem::path& file, char comment_char)
    : text_(text), file_(file), comment_char_(comment_char) {}

void TokenStream::skip_blanks(bool cross_lines) {
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '\n') {
      if (!cross_lines) return;
      ++line_;
      ++pos_;
    } else if (is_blank(c)) {
      ++pos_;
    } else if (comment_char_ != '\0' && c == comment_char_) {
      while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    } else {
      return;
    }
  }
}

std::string_view TokenStream::next() {
  skip_blanks(true);
  const std::size_t start = pos_;
  while (pos_ < text_.size() && !is_space(text_[pos_]) &&
         !(comment_char_ != '\0' && text_[pos_] == comment_char_))
    ++pos_;
  return text_.substr(start, pos_ - start);
}

std::string_view TokenStream::next_on_line() {
  skip_blanks(false);
  if (pos_ < text_.size() && text_[pos_] == '\n') return {};
  return next();
}

void TokenStream::skip_rest_of_line() {
  while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
}

bool TokenStream::at_end() {
  skip_blanks(true);
  return pos_ >= text_.size();
}

double TokenStream::number(std::string_view what) {
  const std::string_view token = next();
  if (token.empty()) fail("the file ends where " + std::string(what) + " was expected (truncated?)");
  const auto value = parse_double(token);
  if (!value) fail("expected " + std::string(what) + " but found '" + std::string(token.substr(0, 40)) + "'");
  return *value;
}

long long TokenStream::integer(std::string_view what) {
  const std::string_view token = next();
  if (token.empty()) fail("the file ends where " + std::string(what) + " was expected (truncated?)");
  const auto value = parse_integer(token);
  if (!value) fail("expected " + std::string(what) + " but found '" + std::string(token.substr(0, 40)) + "'");
  return *value;
}

void TokenStream::expect(std::string_view keyword) {
  const std::string_view token = next();
  if (token.empty()) fail("the file ends where '" + std::string(keyword) + "' was expected (truncated?)");
  if (token != keyword)
    fail("expected '" + std::string(keyword) + "' but found '" + std::string(token.substr(0, 40)) + "'");
}

void TokenStream::fail(const std::string& reason) const {
  read_failure(file_, "line " + std::to_string(line_) + ": " + reason);
}

ByteReader::ByteReader(std::string_view bytes, std::size_t offset, const std::filesystem::path& file,
                       bool big_endian)
    : bytes_(bytes), pos_(offset), file_(file), big_endian_(big_endian) {}

void ByteReader::require(std::size_t n, std::string_view what) const {
  if (n > remaining()) {
    read_failure(file_, "the file ends inside " + std::string(what) + " (truncated: " +
                            std::to_string(remaining()) + " bytes left at offset " +
                            std::to_string(pos_) + ", " + std::to_string(n) + " needed)");
  }
}

std::uint64_t ByteReader::unsigned_value(std::size_t size) {
  require(size, "a binary value");
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < size; ++i) {
    const auto byte = static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[pos_ + i]));
    const std::size_t shift = big_endian_ ? (size - 1 - i) * 8 : i * 8;
    value |= byte << shift;
  }
  pos_ += size;
  return value;
}

std::int64_t ByteReader::signed_value(std::size_t size) {
  const std::uint64_t raw = unsigned_value(size);
  if (size == 8) return static_cast<std::int64_t>(raw);
  const std::uint64_t sign = std::uint64_t{1} << (size * 8 - 1);
  return static_cast<std::int64_t>(raw ^ sign) - static_cast<std::int64_t>(sign);
}

void ByteReader::skip(std::size_t n) {
  require(n, "a binary value");
  pos_ += n;
}

std::size_t CornerWelder::KeyHash::operator()(const std::array<std::uint64_t, 3>& k) const {
  std::uint64_t h = 0x9e3779b97f4a7c15ull;
  for (std::uint64_t v : k) h = (h ^ v) * 0x100000001b3ull + (h >> 29);
  return static_cast<std::size_t>(h);
}

int CornerWelder::vertex(const Vec3& p) {
  std::array<std::uint64_t, 3> key{};
  for (int i = 0; i < 3; ++i) key[i] = std::bit_cast<std::uint64_t>(p[i] == 0.0 ? 0.0 : p[i]);
  const auto [it, inserted] = index_.try_emplace(key, static_cast<int>(soup_.vertices.size()));
  if (inserted) soup_.vertices.push_back(p);
  return it->second;
}

void add_polygon(TriangleSoup& soup, const std::vector<int>& polygon) {
  for (std::size_t i = 1; i + 1 < polygon.size(); ++i)
    soup.triangles.push_back({polygon[0], polygon[i], polygon[i + 1]});
}

}  // namespace splitprint::core::detail
