#pragma once
// NEAT genomes: node genes and connection genes with innovation numbers.

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "evovox/cppn/activation.h"

namespace evovox::cppn {

enum class NodeKind { kInput, kOutput, kHidden };

struct NodeGene {
  int id = 0;
  NodeKind kind = NodeKind::kHidden;
  Activation activation = Activation::kLinear;
  bool operator==(const NodeGene&) const = default;
};

struct ConnectionGene {
  int innovation = 0;
  int from = 0;  // node id
  int to = 0;    // node id
  double weight = 0.0;
  bool enabled = true;
  bool operator==(const ConnectionGene&) const = default;
};

// Nodes sorted by id (inputs first: ids 0..inputs-1, then outputs), connections sorted by
// innovation number. Networks are feed-forward: mutations never add a connection that closes
// a cycle.
struct Genome {
  int input_count = 0;
  int output_count = 0;
  std::vector<NodeGene> nodes;
  std::vector<ConnectionGene> connections;

  const NodeGene* find_node(int id) const;
  bool has_connection(int from, int to) const;
  // True when a path of enabled or disabled connections leads from `from` to `to`.
  bool reaches(int from, int to) const;
  int hidden_count() const;
  int enabled_connection_count() const;
  bool operator==(const Genome&) const = default;
};

// Limits on genomes read from files: far above what evolution grows (a 1000-generation run ends
// near 100 nodes), low enough that compiling such a network stays quick.
inline constexpr int kMaxGenomeInputs = 64;
inline constexpr int kMaxGenomeOutputs = 64;
inline constexpr int kMaxGenomeNodes = 4096;
inline constexpr int kMaxGenomeConnections = 65536;

// The invariants every genome of a run keeps (NeatEngine creates and mutates only such
// genomes): 1..kMaxGenomeInputs inputs with ids 0..inputs-1, 1..kMaxGenomeOutputs outputs with
// the next ids, every other node hidden; nodes sorted by unique id; connections with unique
// innovation numbers >= 0, between existing nodes, never into an input, finite weights, no
// cycle; sizes within the limits above. On failure `error` (when given) says which one broke.
bool is_valid(const Genome& genome, std::string* error);

// Innovation numbers and node ids of one run. Within one generation the same structural
// mutation (a connection between the same two nodes, or the split of the same connection)
// gets the same numbers in every genome, as in NEAT.
class InnovationRecord {
 public:
  InnovationRecord() = default;
  InnovationRecord(int next_node_id, int next_innovation) : next_node_id_(next_node_id), next_innovation_(next_innovation) {}

  int connection_innovation(int from, int to);
  struct Split {
    int node_id;
    int in_innovation;   // from -> new node
    int out_innovation;  // new node -> to
  };
  Split split(const ConnectionGene& connection);
  // Forgets this generation's structural mutations (the counters continue).
  void new_generation();

  int next_node_id() const { return next_node_id_; }
  int next_innovation() const { return next_innovation_; }

 private:
  int next_node_id_ = 0;
  int next_innovation_ = 0;
  std::map<std::pair<int, int>, int> connections_;
  std::map<int, Split> splits_;
};

}  // namespace evovox::cppn
