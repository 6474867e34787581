#include "problem.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>

namespace runner
{
    namespace
    {
        std::string trim(const std::string &s)
        {
            const auto b = s.find_first_not_of(" \t\r\n");
            if (b == std::string::npos)
                return "";
            const auto e = s.find_last_not_of(" \t\r\n");
            return s.substr(b, e - b + 1);
        }

        std::string folderOf(const std::string &path)
        {
            const auto slash = path.find_last_of('/');
            return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
        }

        struct Entry
        {
            int line;
            std::string value;
        };

        class Table
        {
        public:
            Table(std::string file, std::map<std::string, Entry> entries)
              : file_(std::move(file)), entries_(std::move(entries))
            {
            }

            bool has(const std::string &key) const
            {
                return entries_.count(key) != 0;
            }

            const Entry &at(const std::string &key) const
            {
                auto it = entries_.find(key);
                if (it == entries_.end())
                    throw std::runtime_error(file_ + ": missing key " + key);
                return it->second;
            }

            double number(const std::string &key) const
            {
                const Entry &e = at(key);
                std::size_t used = 0;
                double v = 0.0;
                try
                {
                    v = std::stod(e.value, &used);
                }
                catch (const std::exception &)
                {
                    used = 0;
                }
                if (used == 0 || used != e.value.size() || !std::isfinite(v))
                    throw std::runtime_error(file_ + ":" + std::to_string(e.line) + ": " + key + " = " +
                                             e.value + ": not a finite number");
                return v;
            }

            std::array<double, 3> triple(const std::string &prefix) const
            {
                return {number(prefix + "x"), number(prefix + "y"), number(prefix + "z")};
            }

        private:
            std::string file_;
            std::map<std::string, Entry> entries_;
        };
    }  // namespace

    Problem readCfg(const std::string &path)
    {
        std::ifstream in(path);
        if (!in)
            throw std::runtime_error(path + ": problem file not found");
        std::map<std::string, Entry> problem, bench;
        std::string section, raw;
        int number = 0;
        while (std::getline(in, raw))
        {
            ++number;
            const std::string line = trim(raw.substr(0, raw.find('#')));
            if (line.empty())
                continue;
            if (line.front() == '[')
            {
                section = trim(line.substr(1, line.size() - 2));
                continue;
            }
            const auto eq = line.find('=');
            if (eq == std::string::npos)
                throw std::runtime_error(path + ":" + std::to_string(number) +
                                         ": expected 'key = value', got '" + line + "'");
            const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
            if (section == "problem")
                problem[key] = Entry{number, value};
            else if (section == "benchmark")
                bench[key] = Entry{number, value};
        }
        const Table p(path, problem), b(path, bench);
        Problem out;
        out.path = path;
        out.name = p.has("name") ? p.at("name").value : path;
        const std::string folder = folderOf(path);
        out.robot = folder + "/" + p.at("robot").value;
        if (p.has("world"))
            out.world = folder + "/" + p.at("world").value;
        for (auto &pair : {std::make_pair(std::string("start."), &out.start),
                           std::make_pair(std::string("goal."), &out.goal)})
        {
            pair.second->position = p.triple(pair.first);
            pair.second->theta = p.number(pair.first + "theta");
            pair.second->axis = p.triple(pair.first + "axis.");
        }
        out.volumeMin = p.triple("volume.min.");
        out.volumeMax = p.triple("volume.max.");
        for (int k = 0; k < 3; ++k)
            if (!(out.volumeMin[k] < out.volumeMax[k]))
                throw std::runtime_error(path + ": volume.max must exceed volume.min on every axis");
        if (b.has("time_limit"))
            out.timeLimit = b.number("time_limit");
        if (b.has("mem_limit"))
            out.memLimit = b.number("mem_limit");
        return out;
    }
}  // namespace runner
