// The OMPL.app .cfg problem as the runner needs it: meshes, start, goal, volume, limits.
#pragma once

#include <array>
#include <string>

namespace runner
{
    struct CfgPose
    {
        std::array<double, 3> position{0.0, 0.0, 0.0};
        double theta = 0.0;
        std::array<double, 3> axis{1.0, 0.0, 0.0};
    };

    struct Problem
    {
        std::string path, name, robot, world;  // mesh paths resolved against the cfg folder
        CfgPose start, goal;
        std::array<double, 3> volumeMin{0.0, 0.0, 0.0}, volumeMax{0.0, 0.0, 0.0};
        double timeLimit = -1.0;  // [benchmark] time_limit, < 0 when absent
        double memLimit = -1.0;   // [benchmark] mem_limit (MB), < 0 when absent
    };

    /// Read the [problem] and [benchmark] sections of an OMPL.app cfg. Throws
    /// std::runtime_error "file:line: key = value: reason" (or "file: missing key K").
    /// [planner] and unknown [problem] keys are ignored here: the Python reader checks them.
    Problem readCfg(const std::string &path);
}  // namespace runner
