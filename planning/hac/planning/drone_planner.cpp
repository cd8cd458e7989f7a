// RRTConnect: Kuffner & LaValle (2000). Sphere tracing: Hart (1996).
#include "hac/planning/drone_planner.hpp"

#include <ompl/base/DiscreteMotionValidator.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "hac/planning/ompl/console.hpp"

namespace hac::planning {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

using Space = ob::RealVectorStateSpace;

Point3 point_of(const ob::State* s) {
  const double* v = s->as<Space::StateType>()->values;
  return {v[0], v[1], v[2]};
}

void set_point(ob::State* s, Point3 p) {
  double* v = s->as<Space::StateType>()->values;
  v[0] = p.x;
  v[1] = p.y;
  v[2] = p.z;
}

/// Valid iff inside the bounds and the user's predicate says free.
class PredicateValidityChecker : public ob::StateValidityChecker {
 public:
  PredicateValidityChecker(ob::SpaceInformation* si, DronePlanner::FreeFn is_free)
      : ob::StateValidityChecker(si), is_free_(std::move(is_free)) {}
  bool isValid(const ob::State* s) const override {
    const Point3 p = point_of(s);
    return si_->satisfiesBounds(s) && is_free_(p.x, p.y, p.z);
  }

 private:
  DronePlanner::FreeFn is_free_;
};

/// Valid iff inside the bounds with clearance above the drone's radius.
class ClearanceValidityChecker : public ob::StateValidityChecker {
 public:
  ClearanceValidityChecker(ob::SpaceInformation* si, DronePlanner::ClearanceFn clearance,
                           double radius)
      : ob::StateValidityChecker(si), clearance_(std::move(clearance)), radius_(radius) {
    specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::EXACT;
  }
  bool isValid(const ob::State* s) const override {
    return si_->satisfiesBounds(s) && margin(point_of(s)) > 0.0;
  }
  double clearance(const ob::State* s) const override { return margin(point_of(s)); }
  /// Clearance left over the radius at `p`.
  double margin(Point3 p) const { return clearance_(p.x, p.y, p.z) - radius_; }

 private:
  DronePlanner::ClearanceFn clearance_;
  double radius_;
};

/// Sphere tracing along the segment: from a point with margin m > 0, nothing within m is an
/// obstacle (the clearance is 1-Lipschitz), so step by max(m, tolerance).
class SphereTracingMotionValidator : public ob::MotionValidator {
 public:
  SphereTracingMotionValidator(ob::SpaceInformation* si,
                               std::shared_ptr<const ClearanceValidityChecker> checker,
                               double tolerance)
      : ob::MotionValidator(si), checker_(std::move(checker)), tolerance_(tolerance) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    double last_ok = 0.0;
    return count(trace(s1, s2, last_ok));
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    double last_ok = 0.0;
    if (count(trace(s1, s2, last_ok))) return true;
    last_valid.second = last_ok;
    if (last_valid.first != nullptr)
      si_->getStateSpace()->interpolate(s1, s2, last_ok, last_valid.first);
    return false;
  }

 private:
  bool count(bool ok) const {
    ok ? ++valid_ : ++invalid_;
    return ok;
  }

  /// True if the segment is free; otherwise `last_ok` is the parameter of the last free point.
  bool trace(const ob::State* s1, const ob::State* s2, double& last_ok) const {
    if (!si_->satisfiesBounds(s1) || !si_->satisfiesBounds(s2)) return false;  // box is convex
    const Point3 a = point_of(s1), b = point_of(s2);
    const double length = std::hypot(b.x - a.x, b.y - a.y, b.z - a.z);
    double travelled = 0.0;
    for (;;) {
      const double u = length > 0.0 ? std::min(travelled / length, 1.0) : 1.0;
      const Point3 p{a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.z + u * (b.z - a.z)};
      const double m = checker_->margin(p);
      if (!(m > 0.0)) return false;
      last_ok = u;
      if (u >= 1.0) return true;
      travelled += std::max(m, tolerance_);
    }
  }

  std::shared_ptr<const ClearanceValidityChecker> checker_;
  double tolerance_;
};

bool valid_box(const Box3& b) {
  return b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z && std::isfinite(b.lo.x) &&
         std::isfinite(b.lo.y) && std::isfinite(b.lo.z) && std::isfinite(b.hi.x) &&
         std::isfinite(b.hi.y) && std::isfinite(b.hi.z);
}

std::shared_ptr<Space> make_space(const Box3& b) {
  auto space = std::make_shared<Space>(3);
  ob::RealVectorBounds bounds(3);
  bounds.setLow(0, b.lo.x);
  bounds.setHigh(0, b.hi.x);
  bounds.setLow(1, b.lo.y);
  bounds.setHigh(1, b.hi.y);
  bounds.setLow(2, b.lo.z);
  bounds.setHigh(2, b.hi.z);
  space->setBounds(bounds);
  return space;
}

ob::PlannerTerminationCondition deadline_in(std::chrono::microseconds budget) {
  return ob::PlannerTerminationCondition([deadline = std::chrono::steady_clock::now() + budget] {
    return std::chrono::steady_clock::now() >= deadline;
  });
}

}  // namespace

struct DronePlanner::Impl {
  std::shared_ptr<Space> space;
  ob::SpaceInformationPtr si;
  std::shared_ptr<og::RRTConnect> planner;
  std::unique_ptr<og::PathSimplifier> simplifier;
  bool last_simplified = false;

  /// Finishes a SpaceInformation whose checker and motion validator are set.
  void finish() {
    si->setup();
    planner = std::make_shared<og::RRTConnect>(si);
    planner->setup();
    simplifier = std::make_unique<og::PathSimplifier>(si);
  }

  std::expected<DronePath, PlanError> plan(Point3 from, Point3 to, const DronePlanOptions& options);
};

std::expected<DronePlanner, PlanError> DronePlanner::with_validity(Box3 bounds, FreeFn is_free,
                                                                   double resolution) {
  if (!valid_box(bounds) || !is_free || !(resolution > 0.0))
    return std::unexpected(PlanError::invalid_argument);
  quiet_ompl_console();
  try {
    auto impl = std::make_unique<Impl>();
    impl->space = make_space(bounds);
    impl->si = std::make_shared<ob::SpaceInformation>(impl->space);
    impl->si->setStateValidityChecker(
        std::make_shared<PredicateValidityChecker>(impl->si.get(), std::move(is_free)));
    impl->si->setMotionValidator(std::make_shared<ob::DiscreteMotionValidator>(impl->si.get()));
    // OMPL's resolution is a fraction of the space's extent.
    impl->si->setStateValidityCheckingResolution(
        std::min(1.0, resolution / impl->space->getMaximumExtent()));
    impl->finish();
    return DronePlanner(std::move(impl));
  } catch (const std::exception&) {
    return std::unexpected(PlanError::internal);
  }
}

std::expected<DronePlanner, PlanError> DronePlanner::with_clearance(Box3 bounds,
                                                                    ClearanceFn clearance,
                                                                    double radius,
                                                                    double tolerance) {
  if (!valid_box(bounds) || !clearance || !(radius >= 0.0) || !(tolerance > 0.0))
    return std::unexpected(PlanError::invalid_argument);
  quiet_ompl_console();
  try {
    auto impl = std::make_unique<Impl>();
    impl->space = make_space(bounds);
    impl->si = std::make_shared<ob::SpaceInformation>(impl->space);
    auto checker =
        std::make_shared<ClearanceValidityChecker>(impl->si.get(), std::move(clearance), radius);
    impl->si->setStateValidityChecker(checker);
    impl->si->setMotionValidator(
        std::make_shared<SphereTracingMotionValidator>(impl->si.get(), checker, tolerance));
    impl->finish();
    return DronePlanner(std::move(impl));
  } catch (const std::exception&) {
    return std::unexpected(PlanError::internal);
  }
}

std::expected<DronePath, PlanError> DronePlanner::Impl::plan(Point3 from, Point3 to,
                                                             const DronePlanOptions& options) {
  last_simplified = false;
  ob::ScopedState<> start(space), goal(space);
  set_point(start.get(), from);
  set_point(goal.get(), to);
  if (!si->isValid(start.get())) return std::unexpected(PlanError::start_invalid);
  if (!si->isValid(goal.get())) return std::unexpected(PlanError::goal_invalid);

  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal);
  planner->clear();
  planner->setProblemDefinition(pdef);
  planner->solve(deadline_in(options.time_budget));
  if (!pdef->hasExactSolution()) return std::unexpected(PlanError::timeout);

  const og::PathGeometric raw = *pdef->getSolutionPath()->as<og::PathGeometric>();
  const auto endpoints_ok = [&](const og::PathGeometric& p) {
    return p.getStateCount() >= 2 && point_of(p.getState(0)) == from &&
           point_of(p.getState(p.getStateCount() - 1)) == to;
  };
  if (!raw.check() || !endpoints_ok(raw)) return std::unexpected(PlanError::internal);

  const og::PathGeometric* chosen = &raw;
  og::PathGeometric shorter(raw);
  if (options.simplify) {
    simplifier->simplify(shorter, deadline_in(options.simplify_budget));
    // FACTS: simplification may return invalid paths; keep it only if it re-checks.
    if (shorter.check() && endpoints_ok(shorter)) {
      chosen = &shorter;
      last_simplified = true;
    }
  }
  DronePath path;
  path.reserve(chosen->getStateCount());
  for (std::size_t i = 0; i < chosen->getStateCount(); ++i)
    path.push_back(point_of(chosen->getState(i)));
  return path;
}

DronePlanner::DronePlanner(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DronePlanner::~DronePlanner() = default;
DronePlanner::DronePlanner(DronePlanner&&) noexcept = default;
DronePlanner& DronePlanner::operator=(DronePlanner&&) noexcept = default;

std::expected<DronePath, PlanError> DronePlanner::plan(Point3 from, Point3 to,
                                                       const DronePlanOptions& options) {
  if (!impl_) return std::unexpected(PlanError::internal);
  try {
    return impl_->plan(from, to, options);
  } catch (const std::exception&) {
    return std::unexpected(PlanError::internal);
  }
}

bool DronePlanner::is_free(Point3 p) const {
  if (!impl_) return false;
  try {
    ob::ScopedState<> s(impl_->space);
    set_point(s.get(), p);
    return impl_->si->isValid(s.get());
  } catch (const std::exception&) {
    return false;
  }
}

bool DronePlanner::segment_free(Point3 a, Point3 b) const {
  if (!impl_) return false;
  try {
    ob::ScopedState<> sa(impl_->space), sb(impl_->space);
    set_point(sa.get(), a);
    set_point(sb.get(), b);
    return impl_->si->isValid(sa.get()) && impl_->si->checkMotion(sa.get(), sb.get());
  } catch (const std::exception&) {
    return false;
  }
}

bool DronePlanner::last_simplified() const {
  return impl_ && impl_->last_simplified;
}

}  // namespace hac::planning
