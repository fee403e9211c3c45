#include "evovox/cppn/genome.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

namespace evovox::cppn {

const NodeGene* Genome::find_node(int id) const {
  auto it = std::lower_bound(nodes.begin(), nodes.end(), id, [](const NodeGene& n, int v) { return n.id < v; });
  return (it != nodes.end() && it->id == id) ? &*it : nullptr;
}

bool Genome::has_connection(int from, int to) const {
  return std::any_of(connections.begin(), connections.end(),
                     [&](const ConnectionGene& c) { return c.from == from && c.to == to; });
}

bool Genome::reaches(int from, int to) const {
  if (from == to) return true;
  std::vector<int> stack{from};
  std::vector<int> seen{from};
  while (!stack.empty()) {
    const int node = stack.back();
    stack.pop_back();
    for (const ConnectionGene& c : connections) {
      if (c.from != node) continue;
      if (c.to == to) return true;
      if (std::find(seen.begin(), seen.end(), c.to) == seen.end()) {
        seen.push_back(c.to);
        stack.push_back(c.to);
      }
    }
  }
  return false;
}

int Genome::hidden_count() const {
  return static_cast<int>(std::count_if(nodes.begin(), nodes.end(), [](const NodeGene& n) { return n.kind == NodeKind::kHidden; }));
}

int Genome::enabled_connection_count() const {
  return static_cast<int>(std::count_if(connections.begin(), connections.end(), [](const ConnectionGene& c) { return c.enabled; }));
}

bool is_valid(const Genome& genome, std::string* error) {
  const auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (genome.input_count < 1 || genome.input_count > kMaxGenomeInputs) {
    return fail("'inputs' = " + std::to_string(genome.input_count) + " (allowed: 1 to " + std::to_string(kMaxGenomeInputs) + ")");
  }
  if (genome.output_count < 1 || genome.output_count > kMaxGenomeOutputs) {
    return fail("'outputs' = " + std::to_string(genome.output_count) + " (allowed: 1 to " + std::to_string(kMaxGenomeOutputs) + ")");
  }
  if (genome.nodes.size() > static_cast<std::size_t>(kMaxGenomeNodes)) {
    return fail(std::to_string(genome.nodes.size()) + " nodes (at most " + std::to_string(kMaxGenomeNodes) + ")");
  }
  if (genome.connections.size() > static_cast<std::size_t>(kMaxGenomeConnections)) {
    return fail(std::to_string(genome.connections.size()) + " connections (at most " + std::to_string(kMaxGenomeConnections) + ")");
  }
  const int fixed = genome.input_count + genome.output_count;
  int inputs = 0, outputs = 0;
  for (std::size_t k = 0; k < genome.nodes.size(); ++k) {
    const NodeGene& n = genome.nodes[k];
    if (n.id < 0) return fail("node id " + std::to_string(n.id) + " is negative");
    if (k > 0 && n.id <= genome.nodes[k - 1].id) return fail("node id " + std::to_string(n.id) + " appears twice");
    const NodeKind expected = n.id < genome.input_count ? NodeKind::kInput : n.id < fixed ? NodeKind::kOutput : NodeKind::kHidden;
    if (n.kind != expected) {
      return fail("node " + std::to_string(n.id) + " must be " +
                  (expected == NodeKind::kInput ? "an input" : expected == NodeKind::kOutput ? "an output" : "hidden") +
                  " (ids 0.." + std::to_string(genome.input_count - 1) + " are the inputs, then " +
                  std::to_string(genome.output_count) + " outputs)");
    }
    inputs += n.kind == NodeKind::kInput;
    outputs += n.kind == NodeKind::kOutput;
  }
  if (inputs != genome.input_count) {
    return fail("'inputs' = " + std::to_string(genome.input_count) + " but the genome has " + std::to_string(inputs) + " input nodes");
  }
  if (outputs != genome.output_count) {
    return fail("'outputs' = " + std::to_string(genome.output_count) + " but the genome has " + std::to_string(outputs) +
                " output nodes");
  }
  std::set<int> innovations;
  std::unordered_map<int, std::vector<int>> successors;
  std::unordered_map<int, int> indegree;
  for (const ConnectionGene& c : genome.connections) {
    const std::string name = "connection " + std::to_string(c.innovation);
    if (c.innovation < 0) return fail(name + ": innovation number is negative");
    if (!innovations.insert(c.innovation).second) return fail(name + ": innovation number appears twice");
    const NodeGene* from = genome.find_node(c.from);
    const NodeGene* to = genome.find_node(c.to);
    if (!from || !to) return fail(name + " joins node " + std::to_string(!from ? c.from : c.to) + ", which does not exist");
    if (to->kind == NodeKind::kInput) return fail(name + " feeds input node " + std::to_string(c.to));
    if (!std::isfinite(c.weight)) return fail(name + ": weight is not finite");
    successors[c.from].push_back(c.to);
    ++indegree[c.to];
  }
  // Kahn's algorithm over every connection (enabled or not: a disabled one may be re-enabled).
  std::vector<int> ready;
  for (const NodeGene& n : genome.nodes) {
    if (indegree[n.id] == 0) ready.push_back(n.id);
  }
  std::size_t visited = 0;
  while (!ready.empty()) {
    const int id = ready.back();
    ready.pop_back();
    ++visited;
    for (int next : successors[id]) {
      if (--indegree[next] == 0) ready.push_back(next);
    }
  }
  if (visited != genome.nodes.size()) return fail("the network has a cycle");
  return true;
}

int InnovationRecord::connection_innovation(int from, int to) {
  const auto key = std::make_pair(from, to);
  auto it = connections_.find(key);
  if (it != connections_.end()) return it->second;
  const int innovation = next_innovation_++;
  connections_.emplace(key, innovation);
  return innovation;
}

InnovationRecord::Split InnovationRecord::split(const ConnectionGene& connection) {
  auto it = splits_.find(connection.innovation);
  if (it != splits_.end()) return it->second;
  Split s{next_node_id_++, 0, 0};
  s.in_innovation = connection_innovation(connection.from, s.node_id);
  s.out_innovation = connection_innovation(s.node_id, connection.to);
  splits_.emplace(connection.innovation, s);
  return s;
}

void InnovationRecord::new_generation() {
  connections_.clear();
  splits_.clear();
}

}  // namespace evovox::cppn
