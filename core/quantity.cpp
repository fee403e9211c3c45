#include "evovox/core/quantity.h"

#include <cassert>

namespace evovox::core {

nlohmann::json named_values(const std::vector<Quantity>& quantities, const std::vector<double>& values) {
  assert(quantities.size() == values.size() && "an evaluation must carry one value per described quantity");
  nlohmann::json doc = nlohmann::json::object();
  for (std::size_t i = 0; i < quantities.size() && i < values.size(); ++i) doc[quantities[i].name] = values[i];
  return doc;
}

}  // namespace evovox::core
