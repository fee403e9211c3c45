#include "evovox/cppn/network.h"

#include <cassert>
#include <map>

namespace evovox::cppn {
namespace {

Eigen::ArrayXd apply_array(Activation activation, const Eigen::ArrayXd& x) {
  switch (activation) {
    case Activation::kSigmoid: return 1.0 / (1.0 + (-x).exp());
    case Activation::kSine: return x.sin();
    case Activation::kCosine: return x.cos();
    case Activation::kGaussian: return (-x.square()).exp();
    case Activation::kLinear: return x;
    case Activation::kSquare: return x.square();
    case Activation::kSqrtAbs: return x.abs().sqrt();
    case Activation::kAbs: return x.abs();
    case Activation::kNegAbs: return -x.abs();
    case Activation::kNegSquare: return -x.square();
    case Activation::kNegSqrtAbs: return -x.abs().sqrt();
  }
  return x;
}

}  // namespace

CompiledNetwork::CompiledNetwork(const Genome& genome) : input_count_(genome.input_count) {
  // Kahn's algorithm over the non-input nodes, in id order among ready nodes for determinism.
  std::map<int, int> pending;  // node id -> unresolved enabled incoming connections
  for (const NodeGene& n : genome.nodes) {
    if (n.kind != NodeKind::kInput) pending[n.id] = 0;
  }
  for (const ConnectionGene& c : genome.connections) {
    if (c.enabled && pending.count(c.to) && pending.count(c.from)) ++pending[c.to];
  }
  std::map<int, int> slot_of;
  for (const NodeGene& n : genome.nodes) {
    if (n.kind == NodeKind::kInput) slot_of[n.id] = static_cast<int>(slot_of.size());
  }
  std::vector<int> order;
  while (order.size() < pending.size()) {
    int ready = -1;
    for (const auto& [id, count] : pending) {
      if (count == 0 && !slot_of.count(id)) {
        ready = id;
        break;
      }
    }
    assert(ready >= 0 && "CPPN genome has a cycle");
    if (ready < 0) break;
    slot_of[ready] = input_count_ + static_cast<int>(order.size());
    order.push_back(ready);
    for (const ConnectionGene& c : genome.connections) {
      if (c.enabled && c.from == ready && pending.count(c.to)) --pending[c.to];
    }
  }
  for (int id : order) {
    const NodeGene* node = genome.find_node(id);
    Step step{node->activation, node->kind == NodeKind::kOutput, {}};
    for (const ConnectionGene& c : genome.connections) {
      if (c.enabled && c.to == id) step.terms.push_back({slot_of.at(c.from), c.weight});
    }
    steps_.push_back(std::move(step));
  }
  for (const NodeGene& n : genome.nodes) {
    if (n.kind == NodeKind::kOutput) output_slots_.push_back(slot_of.at(n.id));
  }
}

Eigen::ArrayXXd CompiledNetwork::evaluate(const Eigen::ArrayXXd& inputs) const {
  assert(inputs.cols() == input_count_);
  const Eigen::Index voxels = inputs.rows();
  Eigen::ArrayXXd slots(voxels, input_count_ + static_cast<Eigen::Index>(steps_.size()));
  slots.leftCols(input_count_) = inputs;
  Eigen::ArrayXd sum(voxels);
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    const Step& step = steps_[k];
    sum.setZero();
    for (const Term& t : step.terms) sum += t.weight * slots.col(t.slot);
    Eigen::ArrayXd value = apply_array(step.activation, sum);
    if (step.is_output) value = value.tanh();
    slots.col(input_count_ + static_cast<Eigen::Index>(k)) = value;
  }
  Eigen::ArrayXXd outputs(voxels, static_cast<Eigen::Index>(output_slots_.size()));
  for (std::size_t o = 0; o < output_slots_.size(); ++o) outputs.col(static_cast<Eigen::Index>(o)) = slots.col(output_slots_[o]);
  return outputs;
}

}  // namespace evovox::cppn
