#include "evovox/materials/material_library.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "builtin_libraries.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& origin, const std::string& what) {
  throw InputError(origin + ": " + what);
}

std::string describe(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

Rgb parse_color(const json& value, const std::string& where) {
  if (!value.is_string()) throw InputError(where + ": field 'color' must be a string \"#rrggbb\"");
  return parse_rgb(value.get<std::string>(), where + ": field 'color'");
}

std::string format_color(const Rgb& c) { return format_rgb(c); }

double number_field(const json& object, const char* field, const std::string& where, bool required,
                    double fallback) {
  auto it = object.find(field);
  if (it == object.end()) {
    if (required) throw InputError(where + ": missing field '" + field + "'");
    return fallback;
  }
  if (!it->is_number()) throw InputError(where + ": field '" + field + "' must be a number");
  return it->get<double>();
}

}  // namespace

Rgb parse_rgb(const std::string& text, const std::string& where) {
  unsigned r = 0, g = 0, b = 0;
  char tail = 0;
  if (text.size() != 7 || std::sscanf(text.c_str(), "#%2x%2x%2x%c", &r, &g, &b, &tail) != 3) {
    throw InputError(where + " = \"" + text + "\" is not a colour of the form \"#rrggbb\"");
  }
  return Rgb{static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g), static_cast<std::uint8_t>(b)};
}

std::string format_rgb(const Rgb& c) {
  char buffer[8];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", c.r, c.g, c.b);
  return buffer;
}

void validate_material(const Material& m, const std::string& origin) {
  const std::string where = origin + ": material '" + m.name + "'";
  if (m.name.empty()) fail(origin, "a material has an empty name");
  auto check = [&](bool ok, const char* field, double value, const char* range) {
    if (!ok) {
      throw InputError(where + ": field '" + field + "' = " + describe(value) +
                       " is outside the allowed range " + range);
    }
  };
  // Ranges far beyond physical values on both sides (diamond is 1.2e12 Pa; VoxCad's default
  // density is 1e6 kg/m^3), but within them a model's matrices stay where the solvers work.
  check(std::isfinite(m.youngs_modulus_pa) && m.youngs_modulus_pa >= 1e-6 && m.youngs_modulus_pa <= 1e15,
        "youngs_modulus_pa", m.youngs_modulus_pa, "1e-6 <= E <= 1e15 Pa");
  check(std::isfinite(m.poisson_ratio) && m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5,
        "poisson_ratio", m.poisson_ratio, "-1 < nu < 0.5");
  check(std::isfinite(m.density_kg_per_m3) && m.density_kg_per_m3 >= 1e-6 && m.density_kg_per_m3 <= 1e9,
        "density_kg_per_m3", m.density_kg_per_m3, "1e-6 <= rho <= 1e9 kg/m^3");
  check(std::isfinite(m.thermal_expansion_per_k), "thermal_expansion_per_k", m.thermal_expansion_per_k,
        "finite");
  check(std::isfinite(m.static_friction) && m.static_friction >= 0.0, "static_friction", m.static_friction,
        "mu_s >= 0");
  check(std::isfinite(m.kinetic_friction) && m.kinetic_friction >= 0.0, "kinetic_friction",
        m.kinetic_friction, "mu_k >= 0");
}

MaterialLibrary::MaterialLibrary(std::string name, std::string description, std::vector<Material> materials,
                                 const std::string& origin)
    : name_(std::move(name)), description_(std::move(description)), materials_(std::move(materials)) {
  if (materials_.empty()) fail(origin, "field 'materials' must list at least one material");
  if (materials_.size() > 255) fail(origin, "field 'materials' lists more than 255 materials");
  std::set<std::string> names;
  for (const Material& m : materials_) {
    validate_material(m, origin);
    if (!names.insert(m.name).second) fail(origin, "material name '" + m.name + "' appears twice");
  }
}

const Material& MaterialLibrary::at(std::size_t index) const {
  if (index == 0 || index > materials_.size()) {
    throw InputError("material library '" + name_ + "': material index " + std::to_string(index) +
                     " is outside the allowed range 1.." + std::to_string(materials_.size()));
  }
  return materials_[index - 1];
}

std::optional<std::size_t> MaterialLibrary::find(std::string_view material_name) const {
  for (std::size_t i = 0; i < materials_.size(); ++i) {
    if (materials_[i].name == material_name) return i + 1;
  }
  return std::nullopt;
}

std::vector<std::size_t> MaterialLibrary::indices_by_stiffness() const {
  std::vector<std::size_t> order(materials_.size());
  std::iota(order.begin(), order.end(), std::size_t{1});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return materials_[a - 1].youngs_modulus_pa < materials_[b - 1].youngs_modulus_pa;
  });
  return order;
}

MaterialLibrary MaterialLibrary::from_json_text(const std::string& text, const std::string& origin) {
  try {
    const json doc = parse_json_text(text, origin);
    if (!doc.is_object()) fail(origin, "the top level must be a JSON object");
    std::string name = doc.value("name", std::string());
    if (name.empty()) fail(origin, "missing or empty field 'name'");
    std::string description = doc.value("description", std::string());
    auto list = doc.find("materials");
    if (list == doc.end() || !list->is_array()) fail(origin, "field 'materials' must be an array");
    std::vector<Material> materials;
    for (std::size_t i = 0; i < list->size(); ++i) {
      const json& item = (*list)[i];
      const std::string where = origin + ": materials[" + std::to_string(i) + "]";
      if (!item.is_object()) throw InputError(where + " must be an object");
      Material m;
      auto name_it = item.find("name");
      if (name_it == item.end() || !name_it->is_string()) throw InputError(where + ": missing string field 'name'");
      m.name = name_it->get<std::string>();
      const std::string named = where + " ('" + m.name + "')";
      m.youngs_modulus_pa = number_field(item, "youngs_modulus_pa", named, true, 0.0);
      m.poisson_ratio = number_field(item, "poisson_ratio", named, true, 0.0);
      m.density_kg_per_m3 = number_field(item, "density_kg_per_m3", named, true, 0.0);
      m.thermal_expansion_per_k = number_field(item, "thermal_expansion_per_k", named, false, 0.0);
      m.actuation_phase_rad = number_field(item, "actuation_phase_rad", named, false, 0.0);
      m.static_friction = number_field(item, "static_friction", named, false, m.static_friction);
      m.kinetic_friction = number_field(item, "kinetic_friction", named, false, m.kinetic_friction);
      if (auto c = item.find("conductive"); c != item.end()) {
        if (!c->is_boolean()) throw InputError(named + ": field 'conductive' must be true or false");
        m.conductive = c->get<bool>();
      }
      if (auto c = item.find("color"); c != item.end()) m.color = parse_color(*c, named);
      m.source = item.value("source", std::string());
      materials.push_back(std::move(m));
    }
    return MaterialLibrary(std::move(name), std::move(description), std::move(materials), origin);
  } catch (const json::exception& e) {
    fail(origin, describe_json_error(e));
  }
}

MaterialLibrary MaterialLibrary::load_file(const std::filesystem::path& path) {
  return from_json_text(read_text_file(path), path.string());
}

std::vector<std::string> MaterialLibrary::builtin_names() {
  std::vector<std::string> names;
  for (const auto& entry : detail::builtin_library_texts()) names.emplace_back(entry.name);
  return names;
}

MaterialLibrary MaterialLibrary::builtin(std::string_view name) {
  for (const auto& entry : detail::builtin_library_texts()) {
    if (entry.name == name) return from_json_text(std::string(entry.json), "<built-in " + std::string(name) + ">");
  }
  std::string known;
  for (const auto& n : builtin_names()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown material library '" + std::string(name) + "' (built-in: " + known +
                   "; or give a path to a JSON file)");
}

MaterialLibrary MaterialLibrary::load(const std::string& name_or_path) {
  const bool looks_like_path = name_or_path.find('/') != std::string::npos ||
                               name_or_path.ends_with(".json") || std::filesystem::exists(name_or_path);
  if (looks_like_path) return load_file(name_or_path);
  return builtin(name_or_path);
}

std::string MaterialLibrary::to_json_text() const {
  json doc;
  doc["name"] = name_;
  doc["description"] = description_;
  doc["materials"] = json::array();
  for (const Material& m : materials_) {
    json item;
    item["name"] = m.name;
    item["youngs_modulus_pa"] = m.youngs_modulus_pa;
    item["poisson_ratio"] = m.poisson_ratio;
    item["density_kg_per_m3"] = m.density_kg_per_m3;
    item["color"] = format_color(m.color);
    item["thermal_expansion_per_k"] = m.thermal_expansion_per_k;
    item["actuation_phase_rad"] = m.actuation_phase_rad;
    item["static_friction"] = m.static_friction;
    item["kinetic_friction"] = m.kinetic_friction;
    if (m.conductive) item["conductive"] = true;
    if (!m.source.empty()) item["source"] = m.source;
    doc["materials"].push_back(item);
  }
  return doc.dump(2) + "\n";
}

bool MaterialLibrary::is_builtin() const {
  const auto names = builtin_names();
  return std::find(names.begin(), names.end(), name_) != names.end() && builtin(name_).to_json_text() == to_json_text();
}

}  // namespace evovox
