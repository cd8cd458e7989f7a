#include "hac/planning/ompl/console.hpp"

#include <ompl/util/Console.h>

#include <mutex>

namespace hac::planning {

void quiet_ompl_console() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });
}

}  // namespace hac::planning
