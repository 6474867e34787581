// OMPL 1.5's geometric planners that stop at their first exact solution, by class name,
// constructed with their default (untuned) parameters, as OMPL.app's benchmark does.
#pragma once

#include <ompl/base/Planner.h>

#include <string>
#include <vector>

namespace runner
{
    /// The planner names accepted by makePlanner, in a stable order.
    const std::vector<std::string> &plannerNames();

    /// A default-constructed planner; throws std::runtime_error for an unknown name.
    ompl::base::PlannerPtr makePlanner(const std::string &name, const ompl::base::SpaceInformationPtr &si);
}  // namespace runner
