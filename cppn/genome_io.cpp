#include "evovox/cppn/genome_io.h"

#include <limits>
#include <sstream>

#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::cppn {
namespace {

const char* kind_name(NodeKind kind) {
  switch (kind) {
    case NodeKind::kInput: return "input";
    case NodeKind::kOutput: return "output";
    case NodeKind::kHidden: return "hidden";
  }
  return "?";
}

NodeKind parse_kind(const std::string& text, const std::string& where) {
  if (text == "input") return NodeKind::kInput;
  if (text == "output") return NodeKind::kOutput;
  if (text == "hidden") return NodeKind::kHidden;
  throw InputError(where + ": field 'kind' = '" + text + "' is not input, output or hidden");
}

}  // namespace

nlohmann::json to_json(const Genome& genome) {
  nlohmann::json doc;
  doc["inputs"] = genome.input_count;
  doc["outputs"] = genome.output_count;
  doc["nodes"] = nlohmann::json::array();
  for (const NodeGene& n : genome.nodes) {
    doc["nodes"].push_back({{"id", n.id}, {"kind", kind_name(n.kind)}, {"activation", std::string(to_string(n.activation))}});
  }
  doc["connections"] = nlohmann::json::array();
  for (const ConnectionGene& c : genome.connections) {
    doc["connections"].push_back(
        {{"innovation", c.innovation}, {"from", c.from}, {"to", c.to}, {"weight", c.weight}, {"enabled", c.enabled}});
  }
  return doc;
}

Genome genome_from_json(const nlohmann::json& doc, const std::string& origin) {
  if (!doc.is_object()) throw InputError(origin + ": a genome must be a JSON object");
  try {
    Genome g;
    g.input_count = json_int(doc.at("inputs"), origin + ": field 'inputs'", 1, kMaxGenomeInputs);
    g.output_count = json_int(doc.at("outputs"), origin + ": field 'outputs'", 1, kMaxGenomeOutputs);
    const auto& nodes = doc.at("nodes");
    const auto& connections = doc.at("connections");
    if (!nodes.is_array() || !connections.is_array()) {
      throw InputError(origin + ": fields 'nodes' and 'connections' must be arrays");
    }
    if (nodes.size() > static_cast<std::size_t>(kMaxGenomeNodes) ||
        connections.size() > static_cast<std::size_t>(kMaxGenomeConnections)) {
      throw InputError(origin + ": " + std::to_string(nodes.size()) + " nodes and " + std::to_string(connections.size()) +
                       " connections (at most " + std::to_string(kMaxGenomeNodes) + " and " +
                       std::to_string(kMaxGenomeConnections) + ")");
    }
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const auto& n = nodes[k];
      const std::string where = origin + ": nodes[" + std::to_string(k) + "]";
      NodeGene node;
      node.id = json_int(n.at("id"), where + ".id", 0, std::numeric_limits<int>::max());
      node.kind = parse_kind(n.at("kind").get<std::string>(), where);
      node.activation = parse_activation(n.at("activation").get<std::string>(), where + ".activation");
      g.nodes.push_back(node);
    }
    std::sort(g.nodes.begin(), g.nodes.end(), [](const NodeGene& a, const NodeGene& b) { return a.id < b.id; });
    for (std::size_t k = 0; k < connections.size(); ++k) {
      const auto& c = connections[k];
      const std::string where = origin + ": connections[" + std::to_string(k) + "]";
      ConnectionGene gene;
      gene.innovation = json_int(c.at("innovation"), where + ".innovation", 0, std::numeric_limits<int>::max());
      gene.from = json_int(c.at("from"), where + ".from", 0, std::numeric_limits<int>::max());
      gene.to = json_int(c.at("to"), where + ".to", 0, std::numeric_limits<int>::max());
      gene.weight = json_number(c.at("weight"), where + ".weight", -std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::max());
      gene.enabled = c.at("enabled").get<bool>();
      g.connections.push_back(gene);
    }
    std::sort(g.connections.begin(), g.connections.end(),
              [](const ConnectionGene& a, const ConnectionGene& b) { return a.innovation < b.innovation; });
    std::string error;
    if (!is_valid(g, &error)) throw InputError(origin + ": not a valid genome: " + error);
    return g;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": malformed genome: " + describe_json_error(e));
  }
}

std::string to_dot(const Genome& genome, const std::vector<std::string>& input_names,
                   const std::vector<std::string>& output_names) {
  std::ostringstream out;
  out << "digraph cppn {\n  rankdir=BT;\n";
  int input = 0, output = 0;
  for (const NodeGene& n : genome.nodes) {
    std::string label = std::to_string(n.id);
    if (n.kind == NodeKind::kInput) {
      if (static_cast<std::size_t>(input) < input_names.size()) label = input_names[static_cast<std::size_t>(input)];
      ++input;
      out << "  n" << n.id << " [label=\"" << label << "\", shape=box];\n";
    } else {
      if (n.kind == NodeKind::kOutput) {
        if (static_cast<std::size_t>(output) < output_names.size()) label = output_names[static_cast<std::size_t>(output)];
        ++output;
      }
      out << "  n" << n.id << " [label=\"" << label << "\\n" << to_string(n.activation) << "\""
          << (n.kind == NodeKind::kOutput ? ", shape=doublecircle" : "") << "];\n";
    }
  }
  for (const ConnectionGene& c : genome.connections) {
    out << "  n" << c.from << " -> n" << c.to << " [label=\"" << c.weight << "\"" << (c.enabled ? "" : ", style=dashed")
        << "];\n";
  }
  out << "}\n";
  return out.str();
}

}  // namespace evovox::cppn
