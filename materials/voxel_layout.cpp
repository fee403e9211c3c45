#include "evovox/materials/voxel_layout.h"

#include <algorithm>
#include <limits>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/json_input.h"

namespace evovox {
namespace {

using nlohmann::json;

// Voxel characters in layer strings: '0'-'9' then 'a'-'z', so one character holds 0..35.
constexpr int kMaxCharacterIndex = 35;

int char_to_index(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'z') return 10 + (c - 'a');
  if (c >= 'A' && c <= 'Z') return 10 + (c - 'A');
  return -1;
}

char index_to_char(int i) { return i < 10 ? static_cast<char>('0' + i) : static_cast<char>('a' + (i - 10)); }

void check_size(GridSize size, double voxel_size_m, const std::string& origin) {
  if (size.nx <= 0 || size.ny <= 0 || size.nz <= 0) {
    throw InputError(origin + ": field 'size' = " + std::to_string(size.nx) + "x" + std::to_string(size.ny) + "x" +
                     std::to_string(size.nz) + " must have every dimension >= 1");
  }
  if (size.count() > (std::size_t{1} << 28)) {
    throw InputError(origin + ": field 'size' has more than 2^28 voxels");
  }
  // From a nanometre to a hundred metres: beyond, the element matrices' entries (E L, rho L^3)
  // leave the range where double arithmetic is meaningful for the solvers.
  if (!std::isfinite(voxel_size_m) || voxel_size_m < 1e-9 || voxel_size_m > 100.0) {
    std::ostringstream s;
    s << voxel_size_m;
    throw InputError(origin + ": field 'voxel_size_m' = " + s.str() + " is outside the allowed range 1e-9 .. 100 m");
  }
}

}  // namespace

VoxelLayout::VoxelLayout(GridSize size, double voxel_size_m, MaterialIndex fill)
    : size_(size), voxel_size_m_(voxel_size_m) {
  check_size(size, voxel_size_m, "layout");
  materials_.assign(size.count(), fill);
}

VoxelLayout::VoxelLayout(GridSize size, double voxel_size_m, std::vector<MaterialIndex> materials)
    : size_(size), voxel_size_m_(voxel_size_m), materials_(std::move(materials)) {
  check_size(size, voxel_size_m, "layout");
  if (materials_.size() != size.count()) {
    throw InputError("layout: " + std::to_string(materials_.size()) + " voxel values given for a " +
                     std::to_string(size.nx) + "x" + std::to_string(size.ny) + "x" + std::to_string(size.nz) +
                     " grid of " + std::to_string(size.count()) + " voxels");
  }
}

std::size_t VoxelLayout::occupied_count() const {
  return static_cast<std::size_t>(
      std::count_if(materials_.begin(), materials_.end(), [](MaterialIndex m) { return m != kEmptyVoxel; }));
}

MaterialIndex VoxelLayout::max_material_index() const {
  return materials_.empty() ? kEmptyVoxel : *std::max_element(materials_.begin(), materials_.end());
}

int VoxelLayout::face_connected_components() const {
  std::vector<int> label(materials_.size(), -1);
  std::vector<std::size_t> stack;
  int components = 0;
  const int offsets[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int z = 0; z < size_.nz; ++z)
    for (int y = 0; y < size_.ny; ++y)
      for (int x = 0; x < size_.nx; ++x) {
        const std::size_t start = linear_index(x, y, z);
        if (materials_[start] == kEmptyVoxel || label[start] >= 0) continue;
        label[start] = components;
        stack.push_back(start);
        while (!stack.empty()) {
          const std::size_t v = stack.back();
          stack.pop_back();
          const int vx = static_cast<int>(v % static_cast<std::size_t>(size_.nx));
          const int vy = static_cast<int>((v / static_cast<std::size_t>(size_.nx)) % static_cast<std::size_t>(size_.ny));
          const int vz = static_cast<int>(v / (static_cast<std::size_t>(size_.nx) * static_cast<std::size_t>(size_.ny)));
          for (const auto& o : offsets) {
            const int ax = vx + o[0], ay = vy + o[1], az = vz + o[2];
            if (!contains(ax, ay, az)) continue;
            const std::size_t a = linear_index(ax, ay, az);
            if (materials_[a] == kEmptyVoxel || label[a] >= 0) continue;
            label[a] = components;
            stack.push_back(a);
          }
        }
        ++components;
      }
  return components;
}

VoxelLayout VoxelLayout::from_json_text(const std::string& text, const std::string& origin) {
  const json doc = parse_json_text(text, origin);
  if (!doc.is_object()) throw InputError(origin + ": the top level must be a JSON object");
  if (auto f = doc.find("format"); f != doc.end() && *f != "evovox-layout") {
    throw InputError(origin + ": field 'format' must be \"evovox-layout\"");
  }
  auto size_it = doc.find("size");
  if (size_it == doc.end() || !size_it->is_array() || size_it->size() != 3) {
    throw InputError(origin + ": field 'size' must be an array of three integers [nx, ny, nz]");
  }
  // Each side at most 2^20 so that the voxel count cannot wrap; check_size() refuses sides < 1.
  const auto side = [&](std::size_t k) {
    return json_int((*size_it)[k], origin + ": field 'size[" + std::to_string(k) + "]'", std::numeric_limits<int>::min(), 1 << 20);
  };
  const GridSize size{side(0), side(1), side(2)};
  auto vs = doc.find("voxel_size_m");
  if (vs == doc.end() || !vs->is_number()) throw InputError(origin + ": field 'voxel_size_m' must be a number");
  const double voxel_size_m = vs->get<double>();
  check_size(size, voxel_size_m, origin);

  auto layers = doc.find("layers");
  if (layers == doc.end() || !layers->is_array()) {
    throw InputError(origin + ": field 'layers' must be an array of nz layers");
  }
  if (static_cast<int>(layers->size()) != size.nz) {
    throw InputError(origin + ": field 'layers' has " + std::to_string(layers->size()) +
                     " layers but 'size' says nz = " + std::to_string(size.nz));
  }
  std::vector<MaterialIndex> materials(size.count(), kEmptyVoxel);
  VoxelLayout layout;
  layout.size_ = size;
  layout.voxel_size_m_ = voxel_size_m;
  for (int z = 0; z < size.nz; ++z) {
    const json& layer = (*layers)[static_cast<std::size_t>(z)];
    const std::string where = origin + ": layers[" + std::to_string(z) + "]";
    if (!layer.is_array() || static_cast<int>(layer.size()) != size.ny) {
      throw InputError(where + " must be an array of ny = " + std::to_string(size.ny) + " row strings");
    }
    for (int row = 0; row < size.ny; ++row) {
      const json& line = layer[static_cast<std::size_t>(row)];
      const std::string row_where = where + "[" + std::to_string(row) + "]";
      if (!line.is_string()) throw InputError(row_where + " must be a string");
      const std::string s = line.get<std::string>();
      if (static_cast<int>(s.size()) != size.nx) {
        throw InputError(row_where + " has " + std::to_string(s.size()) + " characters but 'size' says nx = " +
                         std::to_string(size.nx));
      }
      // Rows are written top (y = ny - 1) first, so the text looks like the part.
      const int y = size.ny - 1 - row;
      for (int x = 0; x < size.nx; ++x) {
        const int m = char_to_index(s[static_cast<std::size_t>(x)]);
        if (m < 0) {
          throw InputError(row_where + ": character '" + std::string(1, s[static_cast<std::size_t>(x)]) +
                           "' at column " + std::to_string(x) + " is not a material index (allowed 0-9, a-z)");
        }
        materials[layout.linear_index(x, y, z)] = static_cast<MaterialIndex>(m);
      }
    }
  }
  layout.materials_ = std::move(materials);
  if (auto lib = doc.find("materials"); lib != doc.end()) {
    // A built-in library by name, or a whole library object (the material-library format).
    if (lib->is_string()) {
      const std::string name = lib->get<std::string>();
      const auto names = MaterialLibrary::builtin_names();
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        std::string known;
        for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
        throw InputError(origin + ": field 'materials' = '" + name + "' is not a built-in library (" + known +
                         "); give the library itself as an object");
      }
      layout.library_ = std::make_shared<const MaterialLibrary>(MaterialLibrary::builtin(name));
    } else if (lib->is_object()) {
      layout.library_ = std::make_shared<const MaterialLibrary>(
          MaterialLibrary::from_json_text(lib->dump(), origin + ": field 'materials'"));
    } else {
      throw InputError(origin + ": field 'materials' must be a library name or a library object");
    }
    if (layout.max_material_index() > layout.library_->size()) {
      throw InputError(origin + ": material index " + std::to_string(layout.max_material_index()) +
                       " is outside the recorded library '" + layout.library_->name() + "' (" +
                       std::to_string(layout.library_->size()) + " materials)");
    }
  }
  if (auto control = doc.find("control"); control != doc.end()) {
    const std::string where = origin + ": field 'control'";
    if (!control->is_object() || !control->contains("frequency_hz") || !control->contains("phase_offsets_rad") ||
        !control->at("frequency_hz").is_number() || !control->at("phase_offsets_rad").is_array()) {
      throw InputError(where + " must be an object with a number 'frequency_hz' and an array 'phase_offsets_rad'");
    }
    ActuationControl c;
    c.frequency_hz = control->at("frequency_hz").get<double>();
    for (const json& phase : control->at("phase_offsets_rad")) {
      if (!phase.is_number()) throw InputError(where + ": 'phase_offsets_rad' must hold numbers only");
      c.phase_offsets_rad.push_back(phase.get<double>());
    }
    try {
      layout.set_control(std::move(c));
    } catch (const InputError& e) {
      throw InputError(where + ": " + std::string(e.what()).substr(std::string("layout: control ").size()));
    }
  }
  if (auto closed = doc.find("closed_loop"); closed != doc.end()) {
    const std::string where = origin + ": field 'closed_loop'";
    if (!closed->is_object() || !closed->contains("synapses") || !closed->at("synapses").is_array()) {
      throw InputError(where + " must be an object with an array 'synapses' (one string of 16 '+', '-', '0' per grid voxel)");
    }
    ClosedLoopControl c;
    const auto number = [&](const char* name, double fallback) {
      auto it = closed->find(name);
      if (it == closed->end()) return fallback;
      if (!it->is_number()) throw InputError(where + ": '" + name + "' must be a number");
      return it->get<double>();
    };
    c.clock_frequency_hz = number("clock_frequency_hz", c.clock_frequency_hz);
    c.strain_amplitude = number("strain_amplitude", c.strain_amplitude);
    c.update_interval_s = number("update_interval_s", c.update_interval_s);
    for (const json& entry : closed->at("synapses")) {
      SynapseWeights w{};
      if (!entry.is_string() || !synapses_from_text(entry.get<std::string>(), &w)) {
        throw InputError(where + ": entry " + std::to_string(c.synapses.size()) + " of 'synapses' must be a string of " +
                         std::to_string(kClosedLoopSynapses) + " characters '+', '-' or '0'");
      }
      c.synapses.push_back(w);
    }
    try {
      layout.set_closed_loop(std::move(c));
    } catch (const InputError& e) {
      throw InputError(where + ": " + std::string(e.what()).substr(std::string("layout: closed_loop ").size()));
    }
  }
  return layout;
}

void VoxelLayout::set_control(std::optional<ActuationControl> control) {
  if (control) {
    if (!(control->frequency_hz > 0.0) || !std::isfinite(control->frequency_hz) || control->frequency_hz > 1e6) {
      throw InputError("layout: control frequency_hz must lie in (0, 1e6] Hz");
    }
    if (control->phase_offsets_rad.size() != size_.count()) {
      throw InputError("layout: control has " + std::to_string(control->phase_offsets_rad.size()) +
                       " phase offsets for " + std::to_string(size_.count()) + " grid voxels");
    }
    for (double phase : control->phase_offsets_rad) {
      if (!std::isfinite(phase) || std::abs(phase) > 1e3) {
        throw InputError("layout: control phase offsets must be finite, |phase| <= 1000 rad");
      }
    }
  }
  if (control && closed_loop_) throw InputError("layout: control cannot join a closed_loop controller: a robot has one controller");
  control_ = std::move(control);
}

void VoxelLayout::set_closed_loop(std::optional<ClosedLoopControl> control) {
  if (control) {
    std::string error;
    if (!control->IsValid(size_.count(), &error)) throw InputError("layout: closed_loop " + error);
    if (control_) throw InputError("layout: closed_loop cannot join an open-loop control: a robot has one controller");
  }
  closed_loop_ = std::move(control);
}

MaterialLibrary library_for(const VoxelLayout& layout, const std::string& option, bool option_given) {
  if (option_given || !layout.library()) return MaterialLibrary::load(option);
  return *layout.library();
}

VoxelLayout VoxelLayout::load_file(const std::filesystem::path& path) {
  return from_json_text(read_text_file(path), path.string());
}

std::string VoxelLayout::to_json_text() const {
  if (max_material_index() > kMaxCharacterIndex) {
    throw InputError("layout: material index " + std::to_string(max_material_index()) +
                     " cannot be written as one character (allowed 0..35)");
  }
  // Written by hand rather than via json::dump so that each row stays on one line.
  std::ostringstream out;
  out.precision(17);
  out << "{\n  \"format\": \"evovox-layout\",\n  \"version\": 1,\n";
  out << "  \"size\": [" << size_.nx << ", " << size_.ny << ", " << size_.nz << "],\n";
  out << "  \"voxel_size_m\": " << voxel_size_m_ << ",\n";
  if (library_) {
    // A built-in library by name; any other in full, so the file stands on its own.
    out << "  \"materials\": "
        << (library_->is_builtin() ? json(library_->name()).dump() : json::parse(library_->to_json_text()).dump())
        << ",\n";
  }
  if (control_) {
    out << "  \"control\": " << json{{"frequency_hz", control_->frequency_hz}, {"phase_offsets_rad", control_->phase_offsets_rad}}.dump()
        << ",\n";
  }
  if (closed_loop_) {
    json synapses = json::array();
    for (const SynapseWeights& w : closed_loop_->synapses) synapses.push_back(synapses_to_text(w));
    out << "  \"closed_loop\": "
        << json{{"clock_frequency_hz", closed_loop_->clock_frequency_hz},
                {"strain_amplitude", closed_loop_->strain_amplitude},
                {"update_interval_s", closed_loop_->update_interval_s},
                {"synapses", synapses}}
               .dump()
        << ",\n";
  }
  out << "  \"layers\": [\n";
  for (int z = 0; z < size_.nz; ++z) {
    out << "    [\n";
    for (int row = 0; row < size_.ny; ++row) {
      const int y = size_.ny - 1 - row;
      std::string s(static_cast<std::size_t>(size_.nx), '0');
      for (int x = 0; x < size_.nx; ++x) s[static_cast<std::size_t>(x)] = index_to_char(at(x, y, z));
      out << "      \"" << s << "\"" << (row + 1 < size_.ny ? ",\n" : "\n");
    }
    out << "    ]" << (z + 1 < size_.nz ? ",\n" : "\n");
  }
  out << "  ]\n}\n";
  return out.str();
}

std::string VoxelLayout::to_json_text_with(const std::vector<std::pair<std::string, std::string>>& fields) const {
  std::string text = to_json_text();
  text.erase(text.find_last_not_of(" \n"));  // the closing brace
  text.erase(text.find_last_not_of(" \n") + 1);
  for (const auto& [key, value] : fields) text += ",\n  " + json(key).dump() + ": " + value;
  return text + "\n}\n";
}

void VoxelLayout::save_file(const std::filesystem::path& path) const { write_file_atomically(path, to_json_text()); }

GridSize parse_grid_size(const std::string& text, const std::string& field) {
  GridSize size{0, 0, 1};
  int parts[3] = {0, 0, 1};
  int count = 0;
  std::size_t pos = 0;
  while (pos <= text.size() && count < 4) {
    const std::size_t next = text.find('x', pos);
    const std::string piece = text.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
    if (piece.empty() || !std::all_of(piece.begin(), piece.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
        piece.size() > 6 || count == 3) {
      throw InputError(field + " = '" + text + "' is not a grid size NXxNY or NXxNYxNZ (positive integers)");
    }
    parts[count++] = std::stoi(piece);
    if (next == std::string::npos) break;
    pos = next + 1;
  }
  if (count < 2 || parts[0] <= 0 || parts[1] <= 0 || parts[2] <= 0) {
    throw InputError(field + " = '" + text + "' is not a grid size NXxNY or NXxNYxNZ (positive integers)");
  }
  size = GridSize{parts[0], parts[1], parts[2]};
  return size;
}

}  // namespace evovox
