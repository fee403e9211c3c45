#include "run_inputs.h"

#include "commands.h"

#include <cstdio>

#include <nlohmann/json.hpp>

#include "evovox/materials/json_input.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"

namespace evovox::cli {

bool names_origin_or_a_file_beside_it(const std::string& message, const std::string& origin) {
  if (message.rfind(origin, 0) == 0) return true;
  const std::size_t colon = message.find(": ");
  if (colon == std::string::npos || colon == 0) return false;
  const std::filesystem::path named(message.substr(0, colon));
  std::error_code error;
  return named.has_parent_path() && named.parent_path() == std::filesystem::path(origin).parent_path() &&
         std::filesystem::is_regular_file(named, error);
}

nlohmann::json read_checkpoint_json(const std::filesystem::path& checkpoint) {
  nlohmann::json doc;
  try {
    doc = read_json_file(checkpoint);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (a corrupt checkpoint)");
  }
  if (!doc.is_object()) throw InputError(checkpoint.string() + ": corrupt checkpoint (not a JSON object)");
  return doc;
}

void restore_checkpoint(core::Evolution& evolution, const core::TaskDescription& task,
                        const std::filesystem::path& checkpoint, bool quiet) {
  with_checkpoint_context(checkpoint, [&]() { evolution.restore(read_checkpoint_json(checkpoint), checkpoint.string()); });
  evolution.check_restored_against(task, checkpoint.string());
  if (!quiet) {
    std::fprintf(stderr, "resuming %s at generation %d\n", checkpoint.parent_path().c_str(), evolution.generation());
  }
}

void refuse_fewer_generations(const core::Evolution& evolution, int generations, const std::filesystem::path& checkpoint) {
  if (evolution.generation() > generations) {
    throw InputError("--generations " + std::to_string(generations) + " is below the " + std::to_string(evolution.generation()) +
                     " generations " + checkpoint.string() + " has finished (allowed: " +
                     std::to_string(evolution.generation()) + " or more)");
  }
}

LoadedLayout load_layout_or_vxa(const std::string& path, const std::string& materials, bool override_materials) {
  LoadedLayout loaded;
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".vxa" || ext == ".vxc") {
    VxaDocument doc = load_vxa_file(path);
    loaded.layout = std::move(doc.layout);
    loaded.library = override_materials ? MaterialLibrary::load(materials) : std::move(doc.library);
    if (ext == ".vxa") loaded.environment = doc.environment;
  } else {
    loaded.layout = VoxelLayout::load_file(path);
    loaded.library = library_for(loaded.layout, materials, override_materials);
  }
  return loaded;
}

int run_catching_errors(const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::fprintf(stderr, "evovox: error: %s\n", e.what());
    return kExitBadUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "evovox: computation failed: %s\n", e.what());
    return kExitComputationFailed;
  }
}

}  // namespace evovox::cli
