#include "evovox/cppn/genome_io.h"

#include <sstream>

#include "evovox/materials/input_error.h"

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
  try {
    Genome g;
    g.input_count = doc.at("inputs").get<int>();
    g.output_count = doc.at("outputs").get<int>();
    for (const auto& n : doc.at("nodes")) {
      NodeGene node;
      node.id = n.at("id").get<int>();
      node.kind = parse_kind(n.at("kind").get<std::string>(), origin);
      node.activation = parse_activation(n.at("activation").get<std::string>(), origin + ": node activation");
      g.nodes.push_back(node);
    }
    std::sort(g.nodes.begin(), g.nodes.end(), [](const NodeGene& a, const NodeGene& b) { return a.id < b.id; });
    for (const auto& c : doc.at("connections")) {
      ConnectionGene gene;
      gene.innovation = c.at("innovation").get<int>();
      gene.from = c.at("from").get<int>();
      gene.to = c.at("to").get<int>();
      gene.weight = c.at("weight").get<double>();
      gene.enabled = c.at("enabled").get<bool>();
      if (!g.find_node(gene.from) || !g.find_node(gene.to)) {
        throw InputError(origin + ": connection " + std::to_string(gene.innovation) + " joins a node that does not exist");
      }
      if (g.find_node(gene.to)->kind == NodeKind::kInput) {
        throw InputError(origin + ": connection " + std::to_string(gene.innovation) + " feeds an input node");
      }
      g.connections.push_back(gene);
    }
    std::sort(g.connections.begin(), g.connections.end(),
              [](const ConnectionGene& a, const ConnectionGene& b) { return a.innovation < b.innovation; });
    for (const ConnectionGene& c : g.connections) {
      Genome without = g;
      // A cycle exists if `to` already reaches `from` through other connections.
      std::erase_if(without.connections, [&](const ConnectionGene& x) { return x.innovation == c.innovation; });
      if (without.reaches(c.to, c.from)) throw InputError(origin + ": the network has a cycle");
    }
    return g;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": malformed genome: " + e.what());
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
