#include "evovox/core/task.h"

namespace evovox::core {

nlohmann::json Task::report(const Evaluation&) const { return nlohmann::json::object(); }

}  // namespace evovox::core
