#pragma once
/// \file
/// The one error type of the planning module.

#include <cstdint>
#include <string_view>

namespace hac::planning {

/// Why a query returned no path. Every planner of this module reports failures this way;
/// no exception (ours or OMPL's) leaves the module.
enum class PlanError : std::uint8_t {
  start_invalid,     ///< the start is outside the map or not a valid (free) state
  goal_invalid,      ///< the goal is outside the map, not free, or among the blocked cells
  unreachable,       ///< the search proved that no path exists (grid planners only)
  timeout,           ///< the time budget ran out before a path was found
  invalid_argument,  ///< malformed options or construction arguments (sizes, bounds, costs)
  internal,          ///< OMPL threw, or a produced path failed validation (a bug: report it)
};

/// A stable lower-case name, e.g. "goal_invalid", for logs and test messages.
std::string_view to_string(PlanError error);

}  // namespace hac::planning
