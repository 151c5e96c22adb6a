#include <splitprint/printer/profile.hpp>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <unistd.h>

namespace splitprint::printer {
namespace {

using nlohmann::json;

class ProfileCategory : public std::error_category {
 public:
  const char* name() const noexcept override { return "splitprint.profile"; }
  std::string message(int value) const override {
    switch (static_cast<ProfileErrc>(value)) {
      case ProfileErrc::unreadable: return "cannot read the printer profile";
      case ProfileErrc::not_json: return "the printer profile is not JSON";
      case ProfileErrc::invalid_field: return "invalid field in the printer profile";
      case ProfileErrc::unwritable: return "cannot write the printer profile";
    }
    return "unknown profile error";
  }
};

// Thrown inside this file only, turned into an Error at the public functions.
struct FieldProblem {
  std::string field;
  std::string reason;
};

std::string number_text(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// Reads one JSON object's fields by dotted path, rejecting unknown keys (they are usually typos).
class ObjectReader {
 public:
  ObjectReader(const json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) throw FieldProblem{path_.empty() ? "(top level)" : path_, "must be a JSON object"};
  }

  void allow_only(std::initializer_list<const char*> keys) const {
    for (const auto& [key, value] : object_.items()) {
      bool known = false;
      for (const char* k : keys) known = known || key == k;
      if (!known) throw FieldProblem{field(key), "unknown field"};
    }
  }

  bool has(const char* key) const { return object_.contains(key) && !object_.at(key).is_null(); }

  const json& at(const char* key) const {
    if (!has(key)) throw FieldProblem{field(key), "missing"};
    return object_.at(key);
  }

  ObjectReader object(const char* key) const { return ObjectReader(at(key), field(key)); }

  double number(const char* key, double min, double max) const {
    const json& v = at(key);
    if (!v.is_number()) throw FieldProblem{field(key), "must be a number"};
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < min || x > max)
      throw FieldProblem{field(key), "must be between " + number_text(min) + " and " + number_text(max) +
                                         " (got " + number_text(x) + ")"};
    return x;
  }

  std::string text(const char* key, bool allow_empty) const {
    const json& v = at(key);
    if (!v.is_string()) throw FieldProblem{field(key), "must be a string"};
    std::string s = v.get<std::string>();
    if (!allow_empty && s.empty()) throw FieldProblem{field(key), "must not be empty"};
    return s;
  }

  std::string field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

 private:
  const json& object_;
  std::string path_;
};

constexpr std::array<int, 11> standard_bauds = {9600,   19200,  38400,  57600,  115200, 230400,
                                                250000, 460800, 500000, 921600, 1000000};

SlicerEngine parse_engine(const ObjectReader& slicer) {
  const std::string engine = slicer.text("engine", false);
  if (engine == "prusaslicer") return SlicerEngine::prusaslicer;
  if (engine == "curaengine") return SlicerEngine::curaengine;
  throw FieldProblem{slicer.field("engine"), "must be \"prusaslicer\" or \"curaengine\" (got \"" + engine + "\")"};
}

PrinterProfile parse_profile(const json& doc, const std::filesystem::path& folder) {
  const ObjectReader top(doc, "");
  top.allow_only({"name", "bed", "nozzle_diameter", "filament", "temperatures", "layer_height", "theta_crit",
                  "serial", "slicer", "gcode"});
  PrinterProfile p;
  p.name = top.text("name", false);

  const ObjectReader bed = top.object("bed");
  bed.allow_only({"x", "y", "height"});
  p.bed_x = bed.number("x", 10.0, 2000.0);
  p.bed_y = bed.number("y", 10.0, 2000.0);
  p.build_height = bed.number("height", 10.0, 2000.0);

  p.nozzle_diameter = top.number("nozzle_diameter", 0.1, 2.0);

  const ObjectReader filament = top.object("filament");
  filament.allow_only({"diameter", "material"});
  p.filament_diameter = filament.number("diameter", 1.0, 3.5);
  p.filament_material = filament.text("material", false);

  const ObjectReader t = top.object("temperatures");
  t.allow_only({"nozzle", "nozzle_first_layer", "nozzle_min", "nozzle_max", "bed", "bed_first_layer", "bed_max"});
  auto& temps = p.temperatures;
  temps.nozzle_max = t.number("nozzle_max", 100.0, 500.0);
  temps.nozzle_min = t.number("nozzle_min", 100.0, temps.nozzle_max);
  temps.nozzle = t.number("nozzle", temps.nozzle_min, temps.nozzle_max);
  temps.nozzle_first_layer = t.number("nozzle_first_layer", temps.nozzle_min, temps.nozzle_max);
  temps.bed_max = t.number("bed_max", 0.0, 200.0);
  temps.bed = t.number("bed", 0.0, temps.bed_max);
  temps.bed_first_layer = t.number("bed_first_layer", 0.0, temps.bed_max);

  // Slicers refuse layers thicker than the nozzle; below 0.05 mm no FDM printer is repeatable.
  p.layer_height = top.number("layer_height", 0.05, p.nozzle_diameter);

  const ObjectReader theta = top.object("theta_crit");
  theta.allow_only({"degrees", "measured"});
  p.theta_crit_deg = theta.number("degrees", 90.0, 180.0);
  if (theta.has("measured")) {
    const ObjectReader measured = theta.object("measured");
    measured.allow_only({"when", "how"});
    p.theta_crit_measurement = ThetaCritMeasurement{measured.text("when", false), measured.text("how", false)};
  }

  const ObjectReader serial = top.object("serial");
  serial.allow_only({"port", "baud"});
  p.serial_port = serial.text("port", false);
  const double baud = serial.number("baud", standard_bauds.front(), standard_bauds.back());
  bool standard = false;
  for (int b : standard_bauds) standard = standard || baud == b;
  if (!standard) throw FieldProblem{serial.field("baud"), "must be a standard rate such as 115200 or 250000"};
  p.baud = static_cast<int>(baud);

  const ObjectReader slicer = top.object("slicer");
  slicer.allow_only({"engine", "config"});
  p.slicer = parse_engine(slicer);
  if (slicer.has("config")) {
    std::filesystem::path config = slicer.text("config", false);
    if (config.is_relative()) config = folder / config;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(config, ec))
      throw FieldProblem{slicer.field("config"), "no such file: " + config.string()};
    p.slicer_config = config;
  }

  const ObjectReader gcode = top.object("gcode");
  gcode.allow_only({"start", "end"});
  p.start_gcode = gcode.text("start", true);
  p.end_gcode = gcode.text("end", true);
  return p;
}

json profile_to_json(const PrinterProfile& p) {
  json theta = {{"degrees", p.theta_crit_deg}};
  if (p.theta_crit_measurement)
    theta["measured"] = {{"when", p.theta_crit_measurement->when}, {"how", p.theta_crit_measurement->how}};
  json slicer = {{"engine", to_string(p.slicer)}};
  if (p.slicer_config) slicer["config"] = p.slicer_config->string();
  const auto& t = p.temperatures;
  return json{{"name", p.name},
              {"bed", {{"x", p.bed_x}, {"y", p.bed_y}, {"height", p.build_height}}},
              {"nozzle_diameter", p.nozzle_diameter},
              {"filament", {{"diameter", p.filament_diameter}, {"material", p.filament_material}}},
              {"temperatures",
               {{"nozzle", t.nozzle},
                {"nozzle_first_layer", t.nozzle_first_layer},
                {"nozzle_min", t.nozzle_min},
                {"nozzle_max", t.nozzle_max},
                {"bed", t.bed},
                {"bed_first_layer", t.bed_first_layer},
                {"bed_max", t.bed_max}}},
              {"layer_height", p.layer_height},
              {"theta_crit", theta},
              {"serial", {{"port", p.serial_port}, {"baud", p.baud}}},
              {"slicer", slicer},
              {"gcode", {{"start", p.start_gcode}, {"end", p.end_gcode}}}};
}

Error field_error(const std::string& source, const FieldProblem& problem) {
  return Error{make_error_code(ProfileErrc::invalid_field),
               source + ": field \"" + problem.field + "\": " + problem.reason};
}

}  // namespace

const std::error_category& profile_category() noexcept {
  static const ProfileCategory category;
  return category;
}

std::error_code make_error_code(ProfileErrc e) noexcept { return {static_cast<int>(e), profile_category()}; }

std::string to_string(SlicerEngine engine) {
  return engine == SlicerEngine::prusaslicer ? "prusaslicer" : "curaengine";
}

Result<PrinterProfile> load_profile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return Error{make_error_code(ProfileErrc::unreadable), file.string() + ": cannot open the printer profile"};
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error{make_error_code(ProfileErrc::unreadable), file.string() + ": read error"};
  json doc;
  try {
    doc = json::parse(text.str());
  } catch (const json::parse_error& e) {
    return Error{make_error_code(ProfileErrc::not_json), file.string() + ": not valid JSON: " + e.what()};
  }
  try {
    return parse_profile(doc, file.parent_path());
  } catch (const FieldProblem& problem) {
    return field_error(file.string(), problem);
  }
}

std::optional<Error> validate_profile(const PrinterProfile& profile, const std::string& source) {
  // One set of rules: the in-memory profile is checked by the same parser that reads files.
  try {
    parse_profile(profile_to_json(profile), std::filesystem::current_path());
  } catch (const FieldProblem& problem) {
    return field_error(source, problem);
  }
  return std::nullopt;
}

std::optional<Error> save_profile(const PrinterProfile& profile, const std::filesystem::path& file) {
  if (auto invalid = validate_profile(profile, file.string())) return invalid;
  const std::filesystem::path temp = file.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out << profile_to_json(profile).dump(2) << "\n";
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temp, ignored);
      return Error{make_error_code(ProfileErrc::unwritable), file.string() + ": cannot write " + temp.string()};
    }
  }
  std::error_code ec;
  std::filesystem::rename(temp, file, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    return Error{make_error_code(ProfileErrc::unwritable), file.string() + ": cannot replace the file: " + ec.message()};
  }
  return std::nullopt;
}

}  // namespace splitprint::printer
