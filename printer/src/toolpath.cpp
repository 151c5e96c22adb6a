#include <splitprint/printer/toolpath.hpp>

#include <splitprint/core/errors.hpp>
#include <splitprint/printer/gcode_line.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>

namespace splitprint::printer {
namespace {

// Extrusions whose heights differ by less than this belong to one layer.
constexpr double layer_z_epsilon = 1e-4;
// Below this an extruding move has no length worth drawing.
constexpr double min_segment_length = 1e-6;
// Arcs are split into chords no longer than this, so the sampling sees their curve.
constexpr double arc_chord_length = 0.2;
// Default bead width when neither the caller nor the file says: PrusaSlicer's for a 0.4 mm nozzle.
constexpr double default_extrusion_width = 0.45;

struct MachineState {
  double x = 0, y = 0, z = 0, e = 0;
  bool absolute_xyz = true;
  bool absolute_e = true;
  double unit = 1.0;  // mm per G-code unit (G20 switches to inches)
};

class ToolpathBuilder {
 public:
  void extrude(const Point2& from, const Point2& to, double z, double filament) {
    const double length = std::hypot(to.x - from.x, to.y - from.y);
    if (length < min_segment_length) return;
    auto it = layers_.lower_bound(z - layer_z_epsilon);
    if (it == layers_.end() || it->first > z + layer_z_epsilon) it = layers_.emplace_hint(it, z, ToolpathLayer{z, {}});
    it->second.segments.push_back({from, to});
    path.filament_length += filament;
    path.extruded_path_length += length;
    Extents& ext = extents_ ? *extents_ : extents_.emplace(Extents{from.x, from.y, z, from.x, from.y, z});
    for (const Point2& p : {from, to}) {
      ext.min_x = std::min(ext.min_x, p.x);
      ext.max_x = std::max(ext.max_x, p.x);
      ext.min_y = std::min(ext.min_y, p.y);
      ext.max_y = std::max(ext.max_y, p.y);
    }
    ext.min_z = std::min(ext.min_z, z);
    ext.max_z = std::max(ext.max_z, z);
  }

  Toolpath finish() {
    for (auto& [z, layer] : layers_) path.layers.push_back(std::move(layer));
    path.extruded_extents = extents_;
    return std::move(path);
  }

  Toolpath path;

 private:
  std::map<double, ToolpathLayer> layers_;
  std::optional<Extents> extents_;
};

// `; external perimeters extrusion width = 0.45mm` (PrusaSlicer) or `;WIDTH:0.45` (its per-feature
// comment); the first one found wins.
std::optional<double> width_from_comment(const std::string& line) {
  for (const char* key : {"; external perimeters extrusion width =", ";WIDTH:"}) {
    if (line.rfind(key, 0) == 0) {
      try {
        const double w = std::stod(line.substr(std::char_traits<char>::length(key)));
        if (w > 0.0 && w < 10.0) return w;
      } catch (const std::exception&) {
      }
    }
  }
  return std::nullopt;
}

std::optional<double> time_elapsed_comment(const std::string& line) {
  constexpr std::string_view key = ";TIME_ELAPSED:";
  if (line.rfind(key, 0) != 0) return std::nullopt;
  try {
    return std::stod(line.substr(key.size()));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

Error gcode_error(const std::string& source, std::size_t line_number, const std::string& reason) {
  return make_error(Errc::malformed_gcode, source + ":" + std::to_string(line_number) + ": " + reason);
}

double word_or(const GcodeCommand& c, char letter, double fallback, double unit) {
  const auto v = c.value(letter);
  return v ? *v * unit : fallback;
}

// Moves the state to the command's target, reporting each extruding piece to the builder.
std::optional<std::string> apply_move(const GcodeCommand& c, MachineState& s, ToolpathBuilder& out) {
  const double u = s.unit;
  auto target = [&](char letter, double current) {
    const auto v = c.value(letter);
    if (!v) return current;
    return s.absolute_xyz ? *v * u : current + *v * u;
  };
  const double x = target('X', s.x), y = target('Y', s.y), z = target('Z', s.z);
  double e = s.e;
  if (const auto v = c.value('E')) e = s.absolute_e ? *v * u : s.e + *v * u;
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(e))
    return std::string("a coordinate is not finite");
  const double de = e - s.e;
  const bool arc = c.number == 2 || c.number == 3;
  if (de > 0.0 && !arc) {
    out.extrude({s.x, s.y}, {x, y}, z, de);
  } else if (de > 0.0) {
    // Centre from I/J (offsets from the start) or from R (the shorter arc for R > 0).
    double cx = 0, cy = 0;
    const double dx = x - s.x, dy = y - s.y;
    if (c.has('R')) {
      const double r = word_or(c, 'R', 0.0, u);
      const double chord = std::hypot(dx, dy);
      if (chord < min_segment_length || std::abs(r) < chord / 2.0) return std::string("the arc radius R cannot reach the end point");
      const double h = std::sqrt(r * r - chord * chord / 4.0) * ((c.number == 2) == (r > 0) ? -1.0 : 1.0);
      cx = s.x + dx / 2.0 - h * dy / chord;
      cy = s.y + dy / 2.0 + h * dx / chord;
    } else {
      cx = s.x + word_or(c, 'I', 0.0, u);
      cy = s.y + word_or(c, 'J', 0.0, u);
    }
    const double radius = std::hypot(s.x - cx, s.y - cy);
    const double a0 = std::atan2(s.y - cy, s.x - cx);
    double sweep = std::atan2(y - cy, x - cx) - a0;
    if (c.number == 2 && sweep >= 0.0) sweep -= 2.0 * std::numbers::pi;  // clockwise
    if (c.number == 3 && sweep <= 0.0) sweep += 2.0 * std::numbers::pi;  // counter-clockwise
    const double arc_length = std::abs(sweep) * radius;
    if (!std::isfinite(arc_length) || arc_length > 1e5) return std::string("the arc is not a finite length");
    const int pieces = std::max(1, static_cast<int>(std::ceil(arc_length / arc_chord_length)));
    Point2 prev{s.x, s.y};
    for (int i = 1; i <= pieces; ++i) {
      const double t = static_cast<double>(i) / pieces;
      const Point2 p = i == pieces ? Point2{x, y}
                                   : Point2{cx + radius * std::cos(a0 + sweep * t), cy + radius * std::sin(a0 + sweep * t)};
      out.extrude(prev, p, s.z + (z - s.z) * t, de / pieces);
      prev = p;
    }
  }
  s.x = x;
  s.y = y;
  s.z = z;
  s.e = e;
  return std::nullopt;
}

void apply_set_position(const GcodeCommand& c, MachineState& s) {
  if (c.words.empty()) {
    s.x = s.y = s.z = s.e = 0.0;
    return;
  }
  s.x = word_or(c, 'X', s.x, s.unit);
  s.y = word_or(c, 'Y', s.y, s.unit);
  s.z = word_or(c, 'Z', s.z, s.unit);
  s.e = word_or(c, 'E', s.e, s.unit);
}

void apply_home(const GcodeCommand& c, MachineState& s) {
  const bool all = !c.has('X') && !c.has('Y') && !c.has('Z');
  if (all || c.has('X')) s.x = 0.0;
  if (all || c.has('Y')) s.y = 0.0;
  if (all || c.has('Z')) s.z = 0.0;
}

}  // namespace

Result<Toolpath> parse_toolpath(std::istream& in, const std::string& source_name) {
  MachineState state;
  ToolpathBuilder builder;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.front() == ';') {
      if (!builder.path.extrusion_width) builder.path.extrusion_width = width_from_comment(line);
      if (const auto t = time_elapsed_comment(line)) builder.path.last_time_elapsed = t;
      continue;
    }
    const std::string command_text = strip_gcode_line(line);
    if (command_text.empty()) continue;
    const auto command = parse_gcode_command(command_text);
    if (!command) return gcode_error(source_name, line_number, command.error().message);
    const GcodeCommand& c = *command;
    if (c.letter == 'G') {
      switch (c.number) {
        case 0: case 1: case 2: case 3:
          if (auto problem = apply_move(c, state, builder)) return gcode_error(source_name, line_number, *problem);
          break;
        case 20: state.unit = 25.4; break;
        case 21: state.unit = 1.0; break;
        case 28: apply_home(c, state); break;
        case 90: state.absolute_xyz = state.absolute_e = true; break;  // Marlin: G90/G91 set E too
        case 91: state.absolute_xyz = state.absolute_e = false; break;
        case 92: apply_set_position(c, state); break;
        default: break;
      }
    } else if (c.letter == 'M' && c.number == 82) {
      state.absolute_e = true;
    } else if (c.letter == 'M' && c.number == 83) {
      state.absolute_e = false;
    }
  }
  if (in.bad()) return make_error(Errc::malformed_gcode, source_name + ": read error after line " + std::to_string(line_number));
  return builder.finish();
}

Result<Toolpath> read_toolpath(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return Error{std::make_error_code(std::errc::no_such_file_or_directory), file.string() + ": cannot open the G-code file"};
  return parse_toolpath(in, file.string());
}

namespace {

// A square grid over one layer pair. Cells hold the lower layer's material, then the signed
// distance to its edge.
class LayerGrid {
 public:
  LayerGrid(double min_x, double min_y, double max_x, double max_y, double cell)
      : cell_(cell), x0_(min_x), y0_(min_y) {
    nx_ = std::max(2, static_cast<int>(std::ceil((max_x - min_x) / cell)) + 1);
    ny_ = std::max(2, static_cast<int>(std::ceil((max_y - min_y) / cell)) + 1);
    material_.assign(static_cast<std::size_t>(nx_) * ny_, 0);
  }

  // Marks every cell whose centre lies within radius of the segment.
  void stamp_bead(const ExtrudedSegment& s, double radius) {
    const double r2 = radius * radius;
    const int i0 = std::max(0, to_cell(std::min(s.from.x, s.to.x) - radius, x0_));
    const int i1 = std::min(nx_ - 1, to_cell(std::max(s.from.x, s.to.x) + radius, x0_) + 1);
    const int j0 = std::max(0, to_cell(std::min(s.from.y, s.to.y) - radius, y0_));
    const int j1 = std::min(ny_ - 1, to_cell(std::max(s.from.y, s.to.y) + radius, y0_) + 1);
    const double dx = s.to.x - s.from.x, dy = s.to.y - s.from.y;
    const double len2 = dx * dx + dy * dy;
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const double px = x0_ + i * cell_ - s.from.x, py = y0_ + j * cell_ - s.from.y;
        const double t = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
        const double qx = px - t * dx, qy = py - t * dy;
        if (qx * qx + qy * qy <= r2) material_[index(i, j)] = 1;
      }
    }
  }

  // Fills what the beads enclose: every empty cell not reachable from the border (4-connected).
  void fill_enclosed() {
    std::vector<std::uint8_t> outside(material_.size(), 0);
    std::vector<int> stack;
    auto push = [&](int i, int j) {
      const std::size_t k = index(i, j);
      if (!material_[k] && !outside[k]) {
        outside[k] = 1;
        stack.push_back(static_cast<int>(k));
      }
    };
    for (int i = 0; i < nx_; ++i) push(i, 0), push(i, ny_ - 1);
    for (int j = 0; j < ny_; ++j) push(0, j), push(nx_ - 1, j);
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const int i = k % nx_, j = k / nx_;
      if (i > 0) push(i - 1, j);
      if (i + 1 < nx_) push(i + 1, j);
      if (j > 0) push(i, j - 1);
      if (j + 1 < ny_) push(i, j + 1);
    }
    for (std::size_t k = 0; k < material_.size(); ++k) material_[k] = outside[k] ? 0 : 1;
  }

  // Signed distance to the material's edge, positive outside: the distance from each cell centre to
  // the nearest centre of the other kind, less the half cell by which that overshoots the edge.
  void compute_signed_distances() {
    const std::vector<double> to_material = squared_distances(1);
    const std::vector<double> to_empty = squared_distances(0);
    signed_distance_.resize(material_.size());
    for (std::size_t k = 0; k < material_.size(); ++k) {
      const double d = material_[k] ? -std::sqrt(to_empty[k]) : std::sqrt(to_material[k]);
      signed_distance_[k] = (d - std::copysign(0.5, d)) * cell_;
    }
  }

  // Bilinear between the four surrounding cell centres, so the sampling adds no step of its own.
  double signed_distance_mm(const Point2& p) const {
    const double u = std::clamp((p.x - x0_) / cell_, 0.0, nx_ - 1.0);
    const double v = std::clamp((p.y - y0_) / cell_, 0.0, ny_ - 1.0);
    const int i = std::min(static_cast<int>(u), nx_ - 2), j = std::min(static_cast<int>(v), ny_ - 2);
    const double fu = u - i, fv = v - j;
    const auto at = [&](int di, int dj) { return signed_distance_[index(i + di, j + dj)]; };
    return (1 - fv) * ((1 - fu) * at(0, 0) + fu * at(1, 0)) + fv * ((1 - fu) * at(0, 1) + fu * at(1, 1));
  }

 private:
  int to_cell(double v, double origin) const { return static_cast<int>(std::floor((v - origin) / cell_)); }
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * nx_ + i; }

  // Exact squared Euclidean distance (in cells) to the nearest cell whose material flag is `target`
  // (Felzenszwalb & Huttenlocher), rows then columns.
  std::vector<double> squared_distances(std::uint8_t target) const {
    // Larger than any squared distance on the grid, small enough to keep the parabola maths exact.
    const double far = 4.0 * (static_cast<double>(nx_) * nx_ + static_cast<double>(ny_) * ny_) + 1.0;
    std::vector<double> out(material_.size());
    std::vector<double> f(static_cast<std::size_t>(std::max(nx_, ny_))), d(f.size());
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) f[i] = material_[index(i, j)] == target ? 0.0 : far;
      transform_1d(f, d, nx_);
      for (int i = 0; i < nx_; ++i) out[index(i, j)] = d[i];
    }
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < ny_; ++j) f[j] = out[index(i, j)];
      transform_1d(f, d, ny_);
      for (int j = 0; j < ny_; ++j) out[index(i, j)] = d[j];
    }
    return out;
  }

  static void transform_1d(const std::vector<double>& f, std::vector<double>& d, int n) {
    std::vector<int> v(n);
    std::vector<double> z(n + 1);
    int k = 0;
    v[0] = 0;
    z[0] = -std::numeric_limits<double>::infinity();
    z[1] = std::numeric_limits<double>::infinity();
    for (int q = 1; q < n; ++q) {
      double s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k]);
      while (s <= z[k]) {
        --k;
        s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k]);
      }
      ++k;
      v[k] = q;
      z[k] = s;
      z[k + 1] = std::numeric_limits<double>::infinity();
    }
    k = 0;
    for (int q = 0; q < n; ++q) {
      while (z[k + 1] < q) ++k;
      d[q] = (q - v[k]) * (q - v[k]) + f[v[k]];
    }
  }

  double cell_;
  double x0_, y0_;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint8_t> material_;
  std::vector<double> signed_distance_;
};

// Cells no bigger than a quarter bead; coarser only when a layer is huge, to bound the memory.
constexpr double cells_per_width = 4.0;
constexpr double max_grid_cells = 16e6;

void extend(Extents& e, const ToolpathLayer& layer) {
  for (const auto& s : layer.segments) {
    for (const Point2& p : {s.from, s.to}) {
      e.min_x = std::min(e.min_x, p.x);
      e.max_x = std::max(e.max_x, p.x);
      e.min_y = std::min(e.min_y, p.y);
      e.max_y = std::max(e.max_y, p.y);
    }
  }
}

// Checks one layer against the one below, appending its violations.
void check_layer(const Toolpath& path, int layer_index, double width, double allowed_offset_per_mm,
                 double tolerance, OverhangReport& report) {
  const ToolpathLayer& below = path.layers[layer_index - 1];
  const ToolpathLayer& layer = path.layers[layer_index];
  const double height = layer.z - below.z;
  const double inf = std::numeric_limits<double>::infinity();
  Extents box{inf, inf, 0, -inf, -inf, 0};
  extend(box, below);
  extend(box, layer);
  const double margin = width * 2.0;
  const double span_x = box.max_x - box.min_x + 2 * margin, span_y = box.max_y - box.min_y + 2 * margin;
  const double cell = std::max(width / cells_per_width, std::sqrt(span_x * span_y / max_grid_cells));
  LayerGrid grid(box.min_x - margin, box.min_y - margin, box.max_x + margin, box.max_y + margin, cell);
  for (const auto& s : below.segments) grid.stamp_bead(s, width / 2.0);
  grid.fill_enclosed();
  grid.compute_signed_distances();

  // The offset of this centreline from the lower one: the lower edge sits half a bead beyond it.
  const double allowed = height * allowed_offset_per_mm + tolerance;
  LayerOverhang summary{layer_index, layer.z, 0.0};
  for (const auto& s : layer.segments) {
    const double dx = s.to.x - s.from.x, dy = s.to.y - s.from.y;
    const double length = std::hypot(dx, dy);
    const int samples = std::max(1, static_cast<int>(std::ceil(length / cell)));
    const double step = length / samples;
    std::optional<OverhangViolation> run;
    auto close_run = [&] {
      if (!run) return;
      summary.unsupported_length += run->length;
      report.violations.push_back(*run);
      run.reset();
    };
    // Sample at the centres of equal pieces; each unsupported piece counts its whole length.
    for (int k = 0; k < samples; ++k) {
      const double t = (k + 0.5) / samples;
      const Point2 p{s.from.x + dx * t, s.from.y + dy * t};
      const double offset = std::max(0.0, grid.signed_distance_mm(p) + width / 2.0);
      const double angle = height > 0 ? std::atan2(offset, height) * 180.0 / std::numbers::pi : 0.0;
      report.worst_angle_deg = std::max(report.worst_angle_deg, angle);
      if (offset <= allowed) {
        close_run();
        continue;
      }
      const Point2 piece_from{s.from.x + dx * (t - 0.5 / samples), s.from.y + dy * (t - 0.5 / samples)};
      const Point2 piece_to{s.from.x + dx * (t + 0.5 / samples), s.from.y + dy * (t + 0.5 / samples)};
      if (!run) run = OverhangViolation{layer_index, layer.z, piece_from, piece_from, 0.0, 0.0, 0.0};
      run->to = piece_to;
      run->length += step;
      if (offset > run->worst_offset) {
        run->worst_offset = offset;
        run->worst_angle_deg = angle;
      }
    }
    close_run();
    report.extruded_length += length;
  }
  if (summary.unsupported_length > 0.0) {
    report.unsupported_length += summary.unsupported_length;
    report.layers.push_back(summary);
  }
}

}  // namespace

OverhangReport analyse_overhangs(const Toolpath& toolpath, const OverhangOptions& options,
                                 const core::ProgressCallback& progress) {
  OverhangReport report;
  report.theta_crit_deg = options.theta_crit_deg;
  report.extrusion_width = options.extrusion_width > 0.0 ? options.extrusion_width
                                                         : toolpath.extrusion_width.value_or(default_extrusion_width);
  report.tolerance = options.tolerance >= 0.0 ? options.tolerance : report.extrusion_width / 4.0;
  // Offset allowed per mm of layer height: tan of the overhang angle from vertical θcrit permits.
  const double overhang_deg = std::clamp(options.theta_crit_deg - 90.0, 0.0, 90.0);
  const double allowed_per_mm =
      overhang_deg >= 90.0 ? std::numeric_limits<double>::infinity() : std::tan(overhang_deg * std::numbers::pi / 180.0);
  const int n = static_cast<int>(toolpath.layers.size());
  for (int i = 1; i < n; ++i) {
    if (progress && !progress(static_cast<double>(i) / n, "toolpath overhangs")) throw core::Cancelled();
    check_layer(toolpath, i, report.extrusion_width, allowed_per_mm, report.tolerance, report);
  }
  std::sort(report.violations.begin(), report.violations.end(),
            [](const OverhangViolation& a, const OverhangViolation& b) { return a.length > b.length; });
  return report;
}

}  // namespace splitprint::printer
