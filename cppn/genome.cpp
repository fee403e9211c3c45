#include "evovox/cppn/genome.h"

#include <algorithm>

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
