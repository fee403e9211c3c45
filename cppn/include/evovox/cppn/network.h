#pragma once
// A genome compiled once into a flat feed-forward program, then evaluated over every voxel at
// once: each step is a weighted sum of earlier columns followed by an activation, on whole
// arrays.

#include <vector>

#include <Eigen/Core>

#include "evovox/cppn/genome.h"

namespace evovox::cppn {

class CompiledNetwork {
 public:
  // Disabled connections are skipped; nodes are ordered topologically. A genome with a cycle
  // is a broken invariant (mutations never create one) and asserts.
  explicit CompiledNetwork(const Genome& genome);

  // `inputs`: one row per voxel, one column per genome input. Returns one row per voxel, one
  // column per output, each in [-1, 1].
  Eigen::ArrayXXd evaluate(const Eigen::ArrayXXd& inputs) const;

  int input_count() const { return input_count_; }
  int output_count() const { return static_cast<int>(output_slots_.size()); }

 private:
  struct Term {
    int slot;
    double weight;
  };
  struct Step {
    Activation activation;
    bool is_output;
    std::vector<Term> terms;
  };
  int input_count_ = 0;
  std::vector<Step> steps_;        // step k writes slot input_count_ + k
  std::vector<int> output_slots_;  // slot of each output, in output order
};

}  // namespace evovox::cppn
