// PLY (ascii, binary_little_endian, binary_big_endian). Reads vertex x, y, z and the face
// vertex_indices (or vertex_index) list; every other element and property is skipped.

#include "mesh_readers.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

namespace splitprint::core::detail {
namespace {

enum class Encoding { ascii, little_endian, big_endian };

struct ScalarType {
  std::size_t size = 0;
  bool is_float = false;
  bool is_signed = false;
};

struct Property {
  std::string name;
  ScalarType type;
  bool is_list = false;
  ScalarType count_type;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

struct Header {
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  std::size_t body_offset = 0;
};

std::optional<ScalarType> scalar_type(std::string_view name) {
  if (name == "char" || name == "int8") return ScalarType{1, false, true};
  if (name == "uchar" || name == "uint8") return ScalarType{1, false, false};
  if (name == "short" || name == "int16") return ScalarType{2, false, true};
  if (name == "ushort" || name == "uint16") return ScalarType{2, false, false};
  if (name == "int" || name == "int32") return ScalarType{4, false, true};
  if (name == "uint" || name == "uint32") return ScalarType{4, false, false};
  if (name == "float" || name == "float32") return ScalarType{4, true, true};
  if (name == "double" || name == "float64") return ScalarType{8, true, true};
  return std::nullopt;
}

int vertex_axis(const Property& p) {
  if (p.is_list) return -1;
  return p.name == "x" ? 0 : p.name == "y" ? 1 : p.name == "z" ? 2 : -1;
}

bool is_index_list(const Property& p) {
  return p.is_list && !p.type.is_float && (p.name == "vertex_indices" || p.name == "vertex_index");
}

const Element* find_element(const Header& header, std::string_view name) {
  for (const Element& e : header.elements)
    if (e.name == name) return &e;
  return nullptr;
}

// Before any data is read: the header must describe a mesh at all.
void check_mesh_elements(const std::filesystem::path& file, const Header& header) {
  const Element* vertex = find_element(header, "vertex");
  if (!vertex) read_failure(file, "the PLY header has no vertex element");
  for (int axis = 0; axis < 3; ++axis) {
    const bool present = std::any_of(vertex->properties.begin(), vertex->properties.end(),
                                     [axis](const Property& p) { return vertex_axis(p) == axis; });
    if (!present) read_failure(file, std::string("the PLY vertex element has no '") + "xyz"[axis] + "' property");
  }
  const Element* face = find_element(header, "face");
  if (!face) read_failure(file, "the PLY header has no face element");
  if (std::none_of(face->properties.begin(), face->properties.end(), is_index_list))
    read_failure(file, "the PLY face element has no integer 'vertex_indices' list");
}

Header parse_header(const std::filesystem::path& file, std::string_view bytes) {
  const std::size_t end = bytes.find("end_header");
  if (end == std::string_view::npos) read_failure(file, "the PLY header has no 'end_header'");
  const std::size_t body = bytes.find('\n', end);
  if (body == std::string_view::npos) read_failure(file, "the file ends right after the PLY header");
  Header header;
  header.body_offset = body + 1;
  TokenStream in(bytes.substr(0, end), file);
  in.expect("ply");
  bool have_format = false;
  while (!in.at_end()) {
    const std::string_view keyword = in.next();
    if (keyword == "format") {
      const std::string_view encoding = in.next_on_line();
      if (encoding == "ascii") header.encoding = Encoding::ascii;
      else if (encoding == "binary_little_endian") header.encoding = Encoding::little_endian;
      else if (encoding == "binary_big_endian") header.encoding = Encoding::big_endian;
      else in.fail("unknown PLY format '" + std::string(encoding.substr(0, 40)) + "'");
      have_format = true;
    } else if (keyword == "element") {
      Element element;
      element.name = std::string(in.next_on_line());
      const long long count = in.integer("the element count");
      if (count < 0) in.fail("element '" + element.name + "' has a negative count");
      element.count = static_cast<std::uint64_t>(count);
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) in.fail("a property comes before any element");
      Property property;
      std::string_view type_name = in.next_on_line();
      if (type_name == "list") {
        property.is_list = true;
        const std::string_view count_name = in.next_on_line();
        const auto count_type = scalar_type(count_name);
        if (!count_type || count_type->is_float)
          in.fail("a list count must have an integer type, not '" + std::string(count_name.substr(0, 40)) + "'");
        property.count_type = *count_type;
        type_name = in.next_on_line();
      }
      const auto type = scalar_type(type_name);
      if (!type) in.fail("unknown PLY property type '" + std::string(type_name.substr(0, 40)) + "'");
      property.type = *type;
      property.name = std::string(in.next_on_line());
      if (property.name.empty()) in.fail("a property has no name");
      header.elements.back().properties.push_back(std::move(property));
    } else if (keyword != "comment" && keyword != "obj_info") {
      in.fail("unknown PLY header line '" + std::string(keyword.substr(0, 40)) + "'");
    }
    in.skip_rest_of_line();
  }
  if (!have_format) read_failure(file, "the PLY header has no 'format' line");
  check_mesh_elements(file, header);
  return header;
}

// One record's values are read through this, whichever the encoding.
class ValueSource {
 public:
  ValueSource(const std::filesystem::path& file, std::string_view bytes, const Header& header)
      : text_(bytes.substr(header.body_offset), file),
        binary_(bytes, header.body_offset, file, header.encoding == Encoding::big_endian),
        ascii_(header.encoding == Encoding::ascii),
        file_(file) {}

  double real(const ScalarType& type) {
    if (ascii_) return text_.number("a PLY value");
    if (type.is_float) return type.size == 4 ? binary_.float32() : binary_.float64();
    return type.is_signed ? static_cast<double>(binary_.signed_value(type.size))
                          : static_cast<double>(binary_.unsigned_value(type.size));
  }

  long long integer(const ScalarType& type) {
    if (ascii_) return text_.integer("a PLY integer");
    if (type.is_float) {
      const double value = type.size == 4 ? binary_.float32() : binary_.float64();
      return std::isfinite(value) && std::abs(value) < 1e18 ? static_cast<long long>(value) : -1;
    }
    if (type.is_signed) return binary_.signed_value(type.size);
    const std::uint64_t value = binary_.unsigned_value(type.size);
    return value > static_cast<std::uint64_t>(LLONG_MAX) ? -1 : static_cast<long long>(value);
  }

  void skip(const Property& property) {
    if (!property.is_list) {
      skip_scalar(property.type);
      return;
    }
    const long long n = integer(property.count_type);
    if (n < 0) fail("a list has a negative length");
    if (!ascii_) {
      if (static_cast<std::uint64_t>(n) > binary_.remaining()) fail("a list is truncated");
      binary_.require(static_cast<std::size_t>(n) * property.type.size, "a list property");
      binary_.skip(static_cast<std::size_t>(n) * property.type.size);
      return;
    }
    for (long long i = 0; i < n; ++i) skip_scalar(property.type);
  }

  // The fewest bytes a record of this element can take: the file must hold count of them.
  std::uint64_t min_record_bytes(const Element& element) const {
    std::uint64_t bytes = 0;
    for (const Property& p : element.properties)
      bytes += ascii_ ? 2 : (p.is_list ? p.count_type.size : p.type.size);
    return bytes;
  }

  std::uint64_t remaining() const { return ascii_ ? text_.remaining_bytes() + 1 : binary_.remaining(); }

  [[noreturn]] void fail(const std::string& reason) const {
    if (ascii_) text_.fail(reason);
    read_failure(file_, "at byte " + std::to_string(binary_.position()) + ": " + reason);
  }

 private:
  void skip_scalar(const ScalarType& type) {
    if (ascii_) text_.number("a PLY value");
    else binary_.skip(type.size);
  }
  TokenStream text_;
  ByteReader binary_;
  bool ascii_;
  const std::filesystem::path& file_;
};

}  // namespace

TriangleSoup read_ply(const std::filesystem::path& file, std::string_view bytes) {
  const Header header = parse_header(file, bytes);
  ValueSource in(file, bytes, header);
  TriangleSoup soup;
  std::vector<int> polygon;
  for (const Element& element : header.elements) {
    const std::uint64_t min_bytes = in.min_record_bytes(element);
    if (min_bytes > 0 && element.count > in.remaining() / min_bytes) {
      read_failure(file, "truncated PLY: element '" + element.name + "' declares " +
                             std::to_string(element.count) + " records, more than the remaining " +
                             std::to_string(in.remaining()) + " bytes can hold");
    }
    if (element.name == "vertex") {
      soup.vertices.reserve(element.count);
      for (std::uint64_t r = 0; r < element.count; ++r) {
        Vec3 p = Vec3::Zero();
        for (const Property& property : element.properties) {
          const int axis = vertex_axis(property);
          if (axis >= 0) p[axis] = in.real(property.type);
          else in.skip(property);
        }
        soup.vertices.push_back(p);
      }
    } else if (element.name == "face") {
      soup.triangles.reserve(element.count);
      for (std::uint64_t r = 0; r < element.count; ++r) {
        for (const Property& property : element.properties) {
          if (!is_index_list(property)) {
            in.skip(property);
            continue;
          }
          const long long n = in.integer(property.count_type);
          if (n < 3) in.fail("face " + std::to_string(r) + " has fewer than 3 vertices");
          if (static_cast<std::uint64_t>(n) > in.remaining()) in.fail("face " + std::to_string(r) + " is truncated");
          polygon.clear();
          for (long long k = 0; k < n; ++k) {
            const long long index = in.integer(property.type);
            if (index < 0 || index > INT_MAX)
              in.fail("face " + std::to_string(r) + " has vertex index " + std::to_string(index) + ", out of range");
            polygon.push_back(static_cast<int>(index));
          }
          add_polygon(soup, polygon);
        }
      }
    } else if (!element.properties.empty()) {  // an element without properties has nothing to skip
      for (std::uint64_t r = 0; r < element.count; ++r)
        for (const Property& property : element.properties) in.skip(property);
    }
  }
  return soup;
}

}  // namespace splitprint::core::detail
