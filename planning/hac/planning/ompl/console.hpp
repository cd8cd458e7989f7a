#pragma once
/// \file
/// OMPL's console, which by default prints an INFO line per planner call.

namespace hac::planning {

/// Lowers OMPL's process-wide log level to warnings, once per process; every planner and
/// space factory of this module calls it. A program that wants another level sets it after
/// creating its first planner.
void quiet_ompl_console();

}  // namespace hac::planning
