#include "hac/planning/plan_error.hpp"

namespace hac::planning {

std::string_view to_string(PlanError error) {
  switch (error) {
    case PlanError::start_invalid:
      return "start_invalid";
    case PlanError::goal_invalid:
      return "goal_invalid";
    case PlanError::unreachable:
      return "unreachable";
    case PlanError::timeout:
      return "timeout";
    case PlanError::invalid_argument:
      return "invalid_argument";
    case PlanError::internal:
      return "internal";
  }
  return "unknown";
}

}  // namespace hac::planning
