#pragma once
// Genomes as JSON (save, load, checkpoints) and as Graphviz DOT (to look at).

#include <string>

#include <nlohmann/json.hpp>

#include "evovox/cppn/genome.h"

namespace evovox::cppn {

nlohmann::json to_json(const Genome& genome);
// Throws InputError naming `origin` on a malformed genome (unknown activation, dangling
// connection, cycle).
Genome genome_from_json(const nlohmann::json& doc, const std::string& origin);
// `input_names` / `output_names` label the fixed nodes; missing names fall back to ids.
std::string to_dot(const Genome& genome, const std::vector<std::string>& input_names = {},
                   const std::vector<std::string>& output_names = {});

}  // namespace evovox::cppn
