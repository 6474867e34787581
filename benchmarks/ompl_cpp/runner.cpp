// ompl_runner: one OMPL planning run on an OMPL.app .cfg problem, planned the way OMPL.app
// plans it (SE3RigidBodyPlanning with its FCL validity checker):
//   * robot and environment loaded with assimp and OMPL.app's flags (meshes.cpp), the
//     robot recentred at the mean of its loaded vertices (getRobotCenter);
//   * FCL 0.7 BVH models of OBBRSS, a state valid when it satisfies the bounds and the
//     placed robot does not collide with the environment (FCLMethodWrapper::isValid);
//   * SE(3) state space with the cfg's volume as position bounds, OMPL's default
//     DiscreteMotionValidator at the default resolution (longest valid segment 1 % of
//     the space's maximum extent), default projections, untuned planners (planners.cpp).
//
// Modes (exit 0 when the run happened, whatever its outcome; 2 with a one-line message on
// bad input):
//   ompl_runner --cfg X.cfg --planner NAME --seed N [--time-limit S] --out DIR [--simplify]
//       writes DIR/result.json and, when a path was found, DIR/solution.path (OMPL.app's
//       robot frame, "x y z qx qy qz qw" per line; DIR/simplified.path with --simplify)
//   ompl_runner --cfg X.cfg --check-path FILE        OMPL's own verdict on a .path (JSON)
//   ompl_runner --cfg X.cfg --planner NAME --seed N --benchmark-log FILE [--runs K]
//       ompl::tools::Benchmark's log for K runs (the reference for the log format)
//   ompl_runner --describe MESH...                   assimp's view of mesh files (JSON lines)
//   ompl_runner --list-planners
#include "meshes.hpp"
#include "planners.hpp"
#include "problem.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/config.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/tools/benchmark/Benchmark.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/util/Time.h>

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
    using Model = fcl::BVHModel<fcl::OBBRSSd>;

    std::shared_ptr<Model> makeModel(const std::vector<runner::Vec3> &corners, const runner::Vec3 &shift)
    {
        std::vector<fcl::Vector3d> points;
        std::vector<fcl::Triangle> triangles;
        points.reserve(corners.size());
        for (const auto &c : corners)
            points.emplace_back(c[0] - shift[0], c[1] - shift[1], c[2] - shift[2]);
        for (std::size_t i = 0; i + 2 < points.size(); i += 3)
            triangles.emplace_back(i, i + 1, i + 2);
        auto model = std::make_shared<Model>();
        model->beginModel();
        model->addSubModel(points, triangles);
        model->endModel();
        model->computeLocalAABB();
        return model;
    }

    // OMPL.app's FCLStateValidityChecker for one rigid body, counting its calls.
    class FclChecker : public ob::StateValidityChecker
    {
    public:
        FclChecker(const ob::SpaceInformationPtr &si, std::shared_ptr<Model> robot, std::shared_ptr<Model> env)
          : ob::StateValidityChecker(si), robot_(std::move(robot)), env_(std::move(env))
        {
        }

        bool isValid(const ob::State *state) const override
        {
            calls_.fetch_add(1, std::memory_order_relaxed);
            if (!si_->satisfiesBounds(state))
                return false;
            if (!env_)
                return true;
            const auto *s = state->as<ob::SE3StateSpace::StateType>();
            const auto &r = s->rotation();
            fcl::Transform3d tf = fcl::Transform3d::Identity();
            tf.translation() = fcl::Vector3d(s->getX(), s->getY(), s->getZ());
            tf.linear() = fcl::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix();
            fcl::CollisionRequestd request;
            fcl::CollisionResultd result;
            return fcl::collide(robot_.get(), tf, env_.get(), fcl::Transform3d::Identity(), request, result) == 0;
        }

        unsigned long calls() const
        {
            return calls_.load();
        }

        void resetCalls()
        {
            calls_.store(0);
        }

    private:
        std::shared_ptr<Model> robot_, env_;
        mutable std::atomic<unsigned long> calls_{0};
    };

    struct Options
    {
        std::string cfg, planner, out, checkPath, benchmarkLog;
        std::vector<std::string> describe;
        unsigned long seed = 0;
        double timeLimit = -1.0;
        unsigned int runs = 1;
        bool simplify = false, listPlanners = false, verbose = false;
    };

    [[noreturn]] void usage(const std::string &message)
    {
        throw std::invalid_argument(message);
    }

    double parseNumber(const std::string &flag, const std::string &value)
    {
        std::size_t used = 0;
        double v = 0.0;
        try
        {
            v = std::stod(value, &used);
        }
        catch (const std::exception &)
        {
            used = 0;
        }
        if (used == 0 || used != value.size() || !std::isfinite(v))
            usage(flag + " " + value + ": not a number");
        return v;
    }

    Options parseArgs(int argc, char **argv)
    {
        Options o;
        bool seedGiven = false;
        for (int i = 1; i < argc; ++i)
        {
            const std::string a = argv[i];
            auto next = [&]() -> std::string {
                if (i + 1 >= argc)
                    usage(a + ": missing value");
                return argv[++i];
            };
            if (a == "--cfg")
                o.cfg = next();
            else if (a == "--planner")
                o.planner = next();
            else if (a == "--out")
                o.out = next();
            else if (a == "--check-path")
                o.checkPath = next();
            else if (a == "--benchmark-log")
                o.benchmarkLog = next();
            else if (a == "--seed")
            {
                const std::string v = next();
                const double s = parseNumber(a, v);
                if (s < 1 || s > 4294967295.0 || s != static_cast<double>(static_cast<unsigned long>(s)))
                    usage("--seed " + v + ": must be a whole number in 1..4294967295 (OMPL refuses 0)");
                o.seed = static_cast<unsigned long>(s);
                seedGiven = true;
            }
            else if (a == "--time-limit")
            {
                const std::string v = next();
                o.timeLimit = parseNumber(a, v);
                if (o.timeLimit <= 0)
                    usage("--time-limit " + v + ": must be positive");
            }
            else if (a == "--runs")
            {
                const std::string v = next();
                const double r = parseNumber(a, v);
                if (r < 1 || r != static_cast<double>(static_cast<unsigned int>(r)))
                    usage("--runs " + v + ": must be a positive whole number");
                o.runs = static_cast<unsigned int>(r);
            }
            else if (a == "--simplify")
                o.simplify = true;
            else if (a == "--verbose")
                o.verbose = true;
            else if (a == "--list-planners")
                o.listPlanners = true;
            else if (a == "--describe")
            {
                while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0)
                    o.describe.emplace_back(argv[++i]);
                if (o.describe.empty())
                    usage("--describe: name at least one mesh file");
            }
            else
                usage(a + ": unknown option");
        }
        if (o.listPlanners || !o.describe.empty())
            return o;
        if (o.cfg.empty())
            usage("--cfg: required");
        if (!o.checkPath.empty())
            return o;
        if (o.planner.empty())
            usage("--planner: required");
        if (!seedGiven)
            usage("--seed: required (runs are seeded to be reproducible)");
        if (o.benchmarkLog.empty() && o.out.empty())
            usage("--out: required");
        return o;
    }

    std::string json(double v)
    {
        if (!std::isfinite(v))
            return "null";
        std::ostringstream os;
        os.precision(std::numeric_limits<double>::max_digits10);
        os << v;
        return os.str();
    }

    std::string json(const std::string &s)
    {
        std::string out = "\"";
        for (char c : s)
        {
            if (c == '"' || c == '\\')
                out += '\\';
            if (static_cast<unsigned char>(c) < 0x20)
                out += ' ';
            else
                out += c;
        }
        return out + "\"";
    }

    std::string json(const runner::Vec3 &v)
    {
        return "[" + json(v[0]) + ", " + json(v[1]) + ", " + json(v[2]) + "]";
    }

    void setPose(ob::ScopedState<ob::SE3StateSpace> &s, const runner::CfgPose &p)
    {
        s->setXYZ(p.position[0], p.position[1], p.position[2]);
        s->rotation().setAxisAngle(p.axis[0], p.axis[1], p.axis[2], p.theta);
    }

    // The problem set up as OMPL.app sets it up, with the robot centre it used.
    struct Setup
    {
        std::shared_ptr<og::SimpleSetup> ss;
        std::shared_ptr<FclChecker> checker;
        runner::Vec3 centre{0.0, 0.0, 0.0};
        std::size_t robotTriangles = 0, envTriangles = 0;
    };

    Setup makeSetup(const runner::Problem &problem)
    {
        Setup out;
        const runner::LoadedMesh robot = runner::loadMesh(problem.robot);
        out.centre = robot.vertexMean;
        out.robotTriangles = robot.triangles.size() / 3;
        std::shared_ptr<Model> env;
        if (!problem.world.empty())
        {
            const runner::LoadedMesh world = runner::loadMesh(problem.world);
            env = makeModel(world.triangles, {0.0, 0.0, 0.0});
            out.envTriangles = world.triangles.size() / 3;
        }
        auto space = std::make_shared<ob::SE3StateSpace>();
        ob::RealVectorBounds bounds(3);
        for (int k = 0; k < 3; ++k)
        {
            bounds.setLow(k, problem.volumeMin[k]);
            bounds.setHigh(k, problem.volumeMax[k]);
        }
        space->setBounds(bounds);
        out.ss = std::make_shared<og::SimpleSetup>(space);
        out.checker = std::make_shared<FclChecker>(out.ss->getSpaceInformation(),
                                                   makeModel(robot.triangles, out.centre), env);
        out.ss->setStateValidityChecker(out.checker);
        ob::ScopedState<ob::SE3StateSpace> start(space), goal(space);
        setPose(start, problem.start);
        setPose(goal, problem.goal);
        out.ss->setStartAndGoalStates(start, goal);
        return out;
    }

    void writePath(const std::string &file, og::PathGeometric &path)
    {
        std::ofstream os(file + ".tmp");
        os.precision(std::numeric_limits<double>::max_digits10);
        for (const ob::State *state : path.getStates())
        {
            const auto *s = state->as<ob::SE3StateSpace::StateType>();
            const auto &r = s->rotation();
            os << s->getX() << ' ' << s->getY() << ' ' << s->getZ() << ' ' << r.x << ' ' << r.y << ' ' << r.z
               << ' ' << r.w << '\n';
        }
        os.close();
        if (!os || std::rename((file + ".tmp").c_str(), file.c_str()) != 0)
            throw std::runtime_error(file + ": cannot write");
    }

    double cpuSeconds()
    {
        rusage usage{};
        getrusage(RUSAGE_SELF, &usage);  // every thread of the process, user + system
        auto seconds = [](const timeval &t) { return static_cast<double>(t.tv_sec) + t.tv_usec * 1e-6; };
        return seconds(usage.ru_utime) + seconds(usage.ru_stime);
    }

    double peakRssMb()
    {
        rusage usage{};
        getrusage(RUSAGE_SELF, &usage);
        return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
    }

    int runPlanner(const Options &o, const runner::Problem &problem)
    {
        const double timeLimit = o.timeLimit > 0 ? o.timeLimit : (problem.timeLimit > 0 ? problem.timeLimit : 10.0);
        ompl::time::point t0 = ompl::time::now();
        Setup setup = makeSetup(problem);
        auto si = setup.ss->getSpaceInformation();
        setup.ss->setPlanner(runner::makePlanner(o.planner, si));
        setup.ss->setup();
        const double setupTime = ompl::time::seconds(ompl::time::now() - t0);
        setup.checker->resetCalls();
        const double cpu0 = cpuSeconds();
        const ob::PlannerStatus status = setup.ss->solve(timeLimit);
        const double solveCpu = cpuSeconds() - cpu0;
        const double solveTime = setup.ss->getLastPlanComputationTime();
        const unsigned long checks = setup.checker->calls();

        ob::PlannerData data(si);
        setup.ss->getPlannerData(data);
        const bool exact = status == ob::PlannerStatus::EXACT_SOLUTION;
        const bool approximate = status == ob::PlannerStatus::APPROXIMATE_SOLUTION;
        std::ostringstream r;
        r << "{\"planner\": " << json(o.planner) << ", \"seed\": " << o.seed << ", \"cfg\": " << json(problem.path)
          << ", \"problem\": " << json(problem.name) << ", \"time_limit\": " << json(timeLimit)
          << ", \"status\": " << json(status.asString()) << ", \"solved\": " << (exact ? "true" : "false")
          << ", \"approximate\": " << (approximate ? "true" : "false") << ", \"time\": " << json(solveTime)
          << ", \"setup_time\": " << json(setupTime) << ", \"cpu_time\": " << json(solveCpu)
          << ", \"collision_checks\": " << checks
          << ", \"checks_per_second\": " << json(solveTime > 0 ? checks / solveTime : 0.0)
          << ", \"checks_per_cpu_second\": " << json(solveCpu > 0 ? checks / solveCpu : 0.0)
          << ", \"graph_states\": " << data.numVertices() << ", \"graph_motions\": " << data.numEdges()
          << ", \"valid_motions\": " << si->getMotionValidator()->getValidMotionCount()
          << ", \"invalid_motions\": " << si->getMotionValidator()->getInvalidMotionCount()
          << ", \"robot_centre\": " << json(setup.centre) << ", \"robot_triangles\": " << setup.robotTriangles
          << ", \"environment_triangles\": " << setup.envTriangles
          << ", \"max_extent\": " << json(si->getMaximumExtent())
          << ", \"longest_valid_segment\": " << json(si->getStateSpace()->getLongestValidSegmentLength())
          << ", \"ompl_version\": " << json(std::to_string(OMPL_MAJOR_VERSION) + "." + std::to_string(OMPL_MINOR_VERSION) + "." + std::to_string(OMPL_PATCH_VERSION)) << ", \"peak_rss_mb\": " << json(peakRssMb());
        std::string pathFile;
        if (exact || approximate)
        {
            og::PathGeometric &path = setup.ss->getSolutionPath();
            pathFile = o.out + "/solution.path";
            writePath(pathFile, path);
            r << ", \"path_states\": " << path.getStateCount() << ", \"path_length\": " << json(path.length())
              << ", \"path_valid\": " << (path.check() ? "true" : "false") << ", \"path_file\": \"solution.path\"";
            if (o.simplify)
            {
                ompl::time::point s0 = ompl::time::now();
                setup.ss->simplifySolution();
                const double simplifyTime = ompl::time::seconds(ompl::time::now() - s0);
                og::PathGeometric &simple = setup.ss->getSolutionPath();
                writePath(o.out + "/simplified.path", simple);
                r << ", \"simplification_time\": " << json(simplifyTime)
                  << ", \"simplified_path_states\": " << simple.getStateCount()
                  << ", \"simplified_path_length\": " << json(simple.length())
                  << ", \"simplified_path_file\": \"simplified.path\"";
            }
        }
        r << "}\n";
        const std::string resultFile = o.out + "/result.json";
        std::ofstream os(resultFile + ".tmp");
        os << r.str();
        os.close();
        if (!os || std::rename((resultFile + ".tmp").c_str(), resultFile.c_str()) != 0)
            throw std::runtime_error(resultFile + ": cannot write");
        return 0;
    }

    int checkPath(const Options &o, const runner::Problem &problem)
    {
        Setup setup = makeSetup(problem);
        setup.ss->setup();
        auto si = setup.ss->getSpaceInformation();
        std::ifstream in(o.checkPath);
        if (!in)
            throw std::runtime_error(o.checkPath + ": path file not found");
        og::PathGeometric path(si);
        ob::ScopedState<ob::SE3StateSpace> s(si->getStateSpace());
        std::string line;
        int number = 0;
        while (std::getline(in, line))
        {
            ++number;
            std::istringstream fields(line);
            double v[7];
            int n = 0;
            while (n < 7 && fields >> v[n])
                ++n;
            if (n == 0)
                continue;
            if (n != 7)
                throw std::runtime_error(o.checkPath + ":" + std::to_string(number) + ": expected 7 numbers");
            s->setXYZ(v[0], v[1], v[2]);
            s->rotation().x = v[3];
            s->rotation().y = v[4];
            s->rotation().z = v[5];
            s->rotation().w = v[6];
            path.append(s.get());
        }
        std::ostringstream r;
        long firstBadState = -1, firstBadMotion = -1;
        std::size_t badStates = 0, badMotions = 0;
        for (std::size_t i = 0; i < path.getStateCount(); ++i)
            if (!si->isValid(path.getState(i)))
            {
                ++badStates;
                if (firstBadState < 0)
                    firstBadState = static_cast<long>(i);
            }
        for (std::size_t i = 0; i + 1 < path.getStateCount(); ++i)
            if (!si->checkMotion(path.getState(i), path.getState(i + 1)))
            {
                ++badMotions;
                if (firstBadMotion < 0)
                    firstBadMotion = static_cast<long>(i);
            }
        r << "{\"states\": " << path.getStateCount() << ", \"invalid_states\": " << badStates
          << ", \"first_invalid_state\": " << firstBadState << ", \"invalid_motions\": " << badMotions
          << ", \"first_invalid_motion\": " << firstBadMotion << ", \"robot_centre\": " << json(setup.centre)
          << ", \"longest_valid_segment\": " << json(si->getStateSpace()->getLongestValidSegmentLength()) << "}";
        std::cout << r.str() << std::endl;
        return 0;
    }

    int benchmarkLog(const Options &o, const runner::Problem &problem)
    {
        const double timeLimit = o.timeLimit > 0 ? o.timeLimit : (problem.timeLimit > 0 ? problem.timeLimit : 10.0);
        Setup setup = makeSetup(problem);
        ompl::tools::Benchmark benchmark(*setup.ss, problem.name);
        benchmark.addPlanner(runner::makePlanner(o.planner, setup.ss->getSpaceInformation()));
        ompl::tools::Benchmark::Request request(timeLimit, problem.memLimit > 0 ? problem.memLimit : 4096.0, o.runs,
                                                0.05, false, false, true);
        benchmark.benchmark(request);
        if (!benchmark.saveResultsToFile(o.benchmarkLog.c_str()))
            throw std::runtime_error(o.benchmarkLog + ": cannot write");
        return 0;
    }
}  // namespace

int main(int argc, char **argv)
{
    Options o;
    try
    {
        o = parseArgs(argc, argv);
    }
    catch (const std::invalid_argument &e)
    {
        std::cerr << "ompl_runner: " << e.what() << std::endl;
        return 2;
    }
    // Seed before any OMPL object exists: every RNG is seeded from this one.
    if (o.seed != 0)
        ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(o.seed));
    ompl::msg::setLogLevel(o.verbose ? ompl::msg::LOG_INFO : ompl::msg::LOG_WARN);
    try
    {
        if (o.listPlanners)
        {
            for (const auto &name : runner::plannerNames())
                std::cout << name << '\n';
            return 0;
        }
        if (!o.describe.empty())
        {
            for (const auto &file : o.describe)
                std::cout << runner::describeJson(runner::loadMesh(file)) << '\n';
            return 0;
        }
        const runner::Problem problem = runner::readCfg(o.cfg);
        if (!o.checkPath.empty())
            return checkPath(o, problem);
        if (!o.benchmarkLog.empty())
            return benchmarkLog(o, problem);
        const auto &names = runner::plannerNames();
        if (std::find(names.begin(), names.end(), o.planner) == names.end())
            runner::makePlanner(o.planner, nullptr);  // throws the located message
        std::filesystem::create_directories(o.out);
        return runPlanner(o, problem);
    }
    catch (const std::exception &e)
    {
        std::cerr << "ompl_runner: " << e.what() << std::endl;
        return 2;
    }
}
