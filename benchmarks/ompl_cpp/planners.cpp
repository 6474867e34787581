#include "planners.hpp"

#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/est/ProjEST.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/pdst/PDST.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rlrt/BiRLRT.h>
#include <ompl/geometric/planners/rlrt/RLRT.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/LazyRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/TRRT.h>
#include <ompl/geometric/planners/rrt/pRRT.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/geometric/planners/sbl/pSBL.h>
#include <ompl/geometric/planners/stride/STRIDE.h>

#include <functional>
#include <map>
#include <stdexcept>

namespace runner
{
    namespace og = ompl::geometric;
    namespace ob = ompl::base;

    namespace
    {
        using Factory = std::function<ob::PlannerPtr(const ob::SpaceInformationPtr &)>;

        template <typename P>
        Factory make()
        {
            return [](const ob::SpaceInformationPtr &si) { return std::make_shared<P>(si); };
        }

        const std::vector<std::pair<std::string, Factory>> &table()
        {
            static const std::vector<std::pair<std::string, Factory>> planners = {
                {"RRTConnect", make<og::RRTConnect>()}, {"RRT", make<og::RRT>()},
                {"LazyRRT", make<og::LazyRRT>()},       {"TRRT", make<og::TRRT>()},
                {"BiTRRT", make<og::BiTRRT>()},         {"pRRT", make<og::pRRT>()},
                {"KPIECE1", make<og::KPIECE1>()},       {"BKPIECE1", make<og::BKPIECE1>()},
                {"LBKPIECE1", make<og::LBKPIECE1>()},   {"EST", make<og::EST>()},
                {"BiEST", make<og::BiEST>()},           {"ProjEST", make<og::ProjEST>()},
                {"SBL", make<og::SBL>()},               {"pSBL", make<og::pSBL>()},
                {"PRM", make<og::PRM>()},               {"LazyPRM", make<og::LazyPRM>()},
                {"STRIDE", make<og::STRIDE>()},         {"PDST", make<og::PDST>()},
                {"RLRT", make<og::RLRT>()},             {"BiRLRT", make<og::BiRLRT>()},
            };
            return planners;
        }
    }  // namespace

    const std::vector<std::string> &plannerNames()
    {
        static const std::vector<std::string> names = [] {
            std::vector<std::string> out;
            for (const auto &entry : table())
                out.push_back(entry.first);
            return out;
        }();
        return names;
    }

    ob::PlannerPtr makePlanner(const std::string &name, const ob::SpaceInformationPtr &si)
    {
        for (const auto &entry : table())
            if (entry.first == name)
                return entry.second(si);
        std::string known;
        for (const auto &n : plannerNames())
            known += (known.empty() ? "" : ", ") + n;
        throw std::runtime_error("--planner " + name + ": unknown planner; known: " + known);
    }
}  // namespace runner
