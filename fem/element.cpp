#include "evovox/fem/element.h"

#include <cassert>
#include <cmath>

namespace evovox::fem {
namespace {

constexpr std::array<int, 3> kQ8Nodes[] = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0},
                                           {0, -1, 0},  {1, 0, 0},  {0, 1, 0}, {-1, 0, 0}};

constexpr std::array<int, 3> kH20Nodes[] = {
    {-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}, {-1, -1, 1}, {1, -1, 1}, {1, 1, 1},
    {-1, 1, 1},   {0, -1, -1}, {1, 0, -1}, {0, 1, -1},  {-1, 0, -1}, {0, -1, 1}, {1, 0, 1},
    {0, 1, 1},    {-1, 0, 1},  {-1, -1, 0}, {1, -1, 0}, {1, 1, 0},   {-1, 1, 0}};

}  // namespace

int nodes_per_element(ElementType type) {
  switch (type) {
    case ElementType::kQ4: return 4;
    case ElementType::kQ8: return 8;
    case ElementType::kH8: return 8;
    case ElementType::kH20: return 20;
  }
  assert(false && "unknown element type");
  return 0;
}

int spatial_dimension(ElementType type) {
  return (type == ElementType::kQ4 || type == ElementType::kQ8) ? 2 : 3;
}

bool is_quadratic(ElementType type) { return type == ElementType::kQ8 || type == ElementType::kH20; }

std::string_view to_string(ElementType type) {
  switch (type) {
    case ElementType::kQ4: return "Q4";
    case ElementType::kQ8: return "Q8";
    case ElementType::kH8: return "H8";
    case ElementType::kH20: return "H20";
  }
  return "?";
}

std::span<const std::array<int, 3>> natural_node_coordinates(ElementType type) {
  switch (type) {
    case ElementType::kQ4: return {kQ8Nodes, 4};
    case ElementType::kQ8: return {kQ8Nodes, 8};
    case ElementType::kH8: return {kH20Nodes, 8};
    case ElementType::kH20: return {kH20Nodes, 20};
  }
  return {};
}

void evaluate_shape_functions(ElementType type, const std::array<double, 3>& xi, std::span<double> values,
                              std::span<std::array<double, 3>> derivatives) {
  const int d = spatial_dimension(type);
  const auto nodes = natural_node_coordinates(type);
  assert(values.size() >= nodes.size() && derivatives.size() >= nodes.size());
  const double scale_linear = 1.0 / static_cast<double>(1 << d);
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    const auto& c = nodes[a];
    std::array<double, 3> derivative{0.0, 0.0, 0.0};
    double value = 0.0;
    int zero_axis = -1;
    for (int k = 0; k < d; ++k) {
      if (c[k] == 0) zero_axis = k;
    }
    // f_k = 1 + xi_k c_k is the 1-D linear factor along axis k.
    auto factor = [&](int k) { return 1.0 + xi[k] * c[k]; };
    auto product_except = [&](int skip1, int skip2) {
      double p = 1.0;
      for (int k = 0; k < d; ++k) {
        if (k != skip1 && k != skip2) p *= factor(k);
      }
      return p;
    };
    if (!is_quadratic(type)) {
      // N = prod_k (1 + xi_k c_k) / 2^d
      value = product_except(-1, -1) * scale_linear;
      for (int j = 0; j < d; ++j) derivative[j] = c[j] * product_except(j, -1) * scale_linear;
    } else if (zero_axis < 0) {
      // Serendipity corner: N = prod_k (1 + xi_k c_k) / 2^d * (sum_k xi_k c_k - (d - 1))
      double s = -(d - 1);
      for (int k = 0; k < d; ++k) s += xi[k] * c[k];
      const double p = product_except(-1, -1) * scale_linear;
      value = p * s;
      for (int j = 0; j < d; ++j) derivative[j] = c[j] * product_except(j, -1) * scale_linear * s + p * c[j];
    } else {
      // Serendipity mid-edge node, c_m = 0: N = (1 - xi_m^2) prod_{k != m} (1 + xi_k c_k) / 2^(d-1)
      const int m = zero_axis;
      const double scale = 2.0 * scale_linear;
      const double q = product_except(m, -1) * scale;
      value = (1.0 - xi[m] * xi[m]) * q;
      for (int j = 0; j < d; ++j) {
        derivative[j] = (j == m) ? -2.0 * xi[m] * q : (1.0 - xi[m] * xi[m]) * c[j] * product_except(m, j) * scale;
      }
    }
    values[a] = value;
    derivatives[a] = derivative;
  }
}

GaussRule1d gauss_legendre(int count) {
  GaussRule1d rule;
  rule.count = count;
  if (count == 2) {
    const double p = 1.0 / std::sqrt(3.0);
    rule.points = {-p, p, 0.0};
    rule.weights = {1.0, 1.0, 0.0};
  } else {
    assert(count == 3 && "only the 2- and 3-point rules are used");
    const double p = std::sqrt(0.6);
    rule.points = {-p, 0.0, p};
    rule.weights = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  }
  return rule;
}

}  // namespace evovox::fem
