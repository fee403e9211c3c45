// CPPN genomes, activation functions, inputs, compiled networks, decoders and their files.

#include <gtest/gtest.h>

#include <cmath>

#include "evovox/cppn/activation.h"
#include "evovox/cppn/decoder.h"
#include "evovox/cppn/genome_io.h"
#include "evovox/cppn/inputs.h"
#include "evovox/cppn/network.h"
#include "evovox/materials/input_error.h"

namespace evovox::cppn {
namespace {

TEST(Activation, FormulasAsDocumented) {
  EXPECT_DOUBLE_EQ(apply(Activation::kSigmoid, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(apply(Activation::kSine, 0.5), std::sin(0.5));
  EXPECT_DOUBLE_EQ(apply(Activation::kCosine, 0.5), std::cos(0.5));
  EXPECT_DOUBLE_EQ(apply(Activation::kGaussian, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(apply(Activation::kGaussian, 2.0), std::exp(-4.0));
  EXPECT_DOUBLE_EQ(apply(Activation::kLinear, -1.5), -1.5);
  EXPECT_DOUBLE_EQ(apply(Activation::kSquare, -3.0), 9.0);
  EXPECT_DOUBLE_EQ(apply(Activation::kSqrtAbs, -4.0), 2.0);
  EXPECT_DOUBLE_EQ(apply(Activation::kAbs, -4.0), 4.0);
  EXPECT_DOUBLE_EQ(apply(Activation::kNegAbs, -4.0), -4.0);
  EXPECT_DOUBLE_EQ(apply(Activation::kNegSquare, 3.0), -9.0);
  EXPECT_DOUBLE_EQ(apply(Activation::kNegSqrtAbs, 9.0), -3.0);
  for (Activation a : all_activations()) EXPECT_EQ(parse_activation(std::string(to_string(a)), "test"), a);
  EXPECT_THROW(parse_activation("relu", "test"), InputError);
  EXPECT_EQ(chapter7_activations().size(), 7u);
}

TEST(Inputs, ScaledToUnitRangeAndSymmetric) {
  const GridSize grid{40, 10, 1};
  const auto inputs = chapter7_inputs();
  const Eigen::ArrayXXd table = input_table(grid, inputs);
  ASSERT_EQ(table.rows(), 400);
  ASSERT_EQ(table.cols(), 11);
  EXPECT_LE(table.maxCoeff(), 1.0);
  EXPECT_GE(table.minCoeff(), -1.0);
  // x of voxel 0 and of voxel 39 are mirror images; z is 0 on a single layer; bias is 1.
  EXPECT_NEAR(table(0, 0), -table(39, 0), 1e-15);
  EXPECT_NEAR(table(0, 0), -1.0 + 1.0 / 40.0, 1e-15);
  EXPECT_DOUBLE_EQ(table.col(2).abs().maxCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(table.col(10).minCoeff(), 1.0);
  // The centre voxel of an odd cube is at distance 0, i.e. d = -1.
  const Eigen::ArrayXXd cube = input_table({3, 3, 3}, {CppnInput::kD});
  EXPECT_DOUBLE_EQ(cube(13, 0), -1.0);
}

Genome one_output_genome(double weight, Activation hidden_activation, bool with_hidden) {
  Genome g;
  g.input_count = 2;  // x, bias
  g.output_count = 1;
  g.nodes = {{0, NodeKind::kInput, Activation::kLinear}, {1, NodeKind::kInput, Activation::kLinear},
             {2, NodeKind::kOutput, Activation::kLinear}};
  if (with_hidden) {
    g.nodes.push_back({3, NodeKind::kHidden, hidden_activation});
    g.connections = {{0, 0, 2, weight, false}, {1, 0, 3, 1.0, true}, {2, 3, 2, weight, true}};
  } else {
    g.connections = {{0, 0, 2, weight, true}};
  }
  return g;
}

TEST(CompiledNetwork, EvaluatesWeightedSumsThroughActivations) {
  Eigen::ArrayXXd inputs(3, 2);
  inputs << -0.5, 1.0, 0.0, 1.0, 0.8, 1.0;
  const Eigen::ArrayXXd direct = CompiledNetwork(one_output_genome(2.0, Activation::kLinear, false)).evaluate(inputs);
  for (int v = 0; v < 3; ++v) EXPECT_DOUBLE_EQ(direct(v, 0), std::tanh(2.0 * inputs(v, 0)));
  // The split connection is disabled and ignored; the hidden square node feeds the output.
  const Eigen::ArrayXXd hidden = CompiledNetwork(one_output_genome(2.0, Activation::kSquare, true)).evaluate(inputs);
  for (int v = 0; v < 3; ++v) EXPECT_DOUBLE_EQ(hidden(v, 0), std::tanh(2.0 * inputs(v, 0) * inputs(v, 0)));
  EXPECT_LE(hidden.abs().maxCoeff(), 1.0);
}

TEST(Decoder, EachKindMapsOutputsAsDocumented) {
  const GridSize grid{4, 1, 1};
  Eigen::ArrayXXd out(4, 4);
  out << -0.9, 0.5, 0.1, -0.2,  //
      -0.1, -0.5, 0.3, 0.9,     //
      0.2, 0.5, 0.9, 0.1,       //
      0.95, 0.6, -0.1, 0.4;
  DecoderSpec threshold{DecoderKind::kStiffOrSoft, {1, 2}, std::nullopt};
  EXPECT_EQ(decode(threshold, out, grid, 1e-3).materials(), (std::vector<MaterialIndex>{1, 1, 2, 2}));
  DecoderSpec ordered{DecoderKind::kOrderedMaterials, {3, 1, 2, 4}, std::nullopt};  // by stiffness
  // Bins of width 0.5 over [-1, 1]: -0.9 -> 0, -0.1 -> 1, 0.2 -> 2, 0.95 -> 3.
  EXPECT_EQ(decode(ordered, out, grid, 1e-3).materials(), (std::vector<MaterialIndex>{3, 1, 2, 4}));
  DecoderSpec presence{DecoderKind::kPresenceArgmax, {5, 6, 7}, std::nullopt};
  // Voxels 0 and 1 absent; voxel 2 argmax of (0.5, 0.9, 0.1) -> 6; voxel 3 argmax (0.6, -0.1, 0.4) -> 5.
  EXPECT_EQ(decode(presence, out, grid, 1e-3).materials(), (std::vector<MaterialIndex>{0, 0, 6, 5}));
  DecoderSpec hierarchical{DecoderKind::kHierarchical, {1, 2, 3}, std::nullopt};
  // Voxel 2: muscle (0.5 > 0), type A (0.9 > 0) -> 2; voxel 3: muscle, type B (-0.1) -> 3.
  EXPECT_EQ(decode(hierarchical, out, grid, 1e-3).materials(), (std::vector<MaterialIndex>{0, 0, 2, 3}));
  // With an envelope, its empty voxels stay empty and all others are filled.
  VoxelLayout envelope(grid, 1e-3, MaterialIndex{1});
  envelope.set(2, 0, 0, kEmptyVoxel);
  presence.envelope = envelope;
  EXPECT_EQ(decode(presence, out, grid, 1e-3).materials(), (std::vector<MaterialIndex>{5, 7, 0, 5}));
  EXPECT_EQ(presence.outputs_needed(), 4);
  DecoderSpec bad{DecoderKind::kStiffOrSoft, {1}, std::nullopt};
  EXPECT_THROW(bad.validate(), InputError);
}

TEST(GenomeIo, JsonRoundTripAndDot) {
  const Genome g = one_output_genome(-1.25, Activation::kGaussian, true);
  const Genome copy = genome_from_json(to_json(g), "copy");
  EXPECT_EQ(copy, g);
  const std::string dot = to_dot(g, {"x", "bias"}, {"material"});
  EXPECT_NE(dot.find("digraph"), std::string::npos);
  EXPECT_NE(dot.find("gaussian"), std::string::npos);
  EXPECT_NE(dot.find("style=dashed"), std::string::npos);  // the disabled connection
}

TEST(GenomeIo, MalformedGenomesAreRefused) {
  nlohmann::json cyclic = to_json(one_output_genome(1.0, Activation::kLinear, true));
  cyclic["connections"].push_back({{"innovation", 9}, {"from", 2}, {"to", 3}, {"weight", 1.0}, {"enabled", true}});
  EXPECT_THROW(genome_from_json(cyclic, "cyclic"), InputError);
  nlohmann::json dangling = to_json(one_output_genome(1.0, Activation::kLinear, false));
  dangling["connections"][0]["to"] = 42;
  EXPECT_THROW(genome_from_json(dangling, "dangling"), InputError);
  nlohmann::json bad_activation = to_json(one_output_genome(1.0, Activation::kLinear, false));
  bad_activation["nodes"][2]["activation"] = "relu";
  EXPECT_THROW(genome_from_json(bad_activation, "activation"), InputError);
  EXPECT_THROW(genome_from_json(nlohmann::json::object(), "empty"), InputError);
}

}  // namespace
}  // namespace evovox::cppn
