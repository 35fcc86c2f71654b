// pybind11 bindings: the sphere-robot validity checker and the 23 OMPL geometric planners of
// the thesis's study (Lei 2018, 6.3), built against the system OMPL (Debian libompl-dev 1.5).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <ompl/base/Planner.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/config.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/util/Time.h>

#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/est/ProjEST.h>
#include <ompl/geometric/planners/fmt/BFMT.h>
#include <ompl/geometric/planners/fmt/FMT.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/pdst/PDST.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/LazyPRMstar.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/prm/SPARS.h>
#include <ompl/geometric/planners/prm/SPARStwo.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/LBTRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/rrt/TRRT.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/geometric/planners/stride/STRIDE.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include "robot_checker.hpp"

namespace py = pybind11;
namespace ob = ompl::base;
namespace og = ompl::geometric;

using Factory = std::function<ob::PlannerPtr(const ob::SpaceInformationPtr &)>;

// Thesis names (MoveIt's) -> OMPL classes, in the order of the thesis's tables.
static const std::vector<std::pair<std::string, Factory>> &registry() {
    static const std::vector<std::pair<std::string, Factory>> r = {
#define GT_PLANNER(NAME, CLS) {NAME, [](const ob::SpaceInformationPtr &si) { return std::make_shared<og::CLS>(si); }}
        GT_PLANNER("SBL", SBL),           GT_PLANNER("EST", EST),
        GT_PLANNER("BiEST", BiEST),       GT_PLANNER("ProjEST", ProjEST),
        GT_PLANNER("KPIECE", KPIECE1),    GT_PLANNER("BKPIECE", BKPIECE1),
        GT_PLANNER("LBKPIECE", LBKPIECE1), GT_PLANNER("RRT", RRT),
        GT_PLANNER("RRTConnect", RRTConnect), GT_PLANNER("PDST", PDST),
        GT_PLANNER("STRIDE", STRIDE),     GT_PLANNER("PRM", PRM),
        GT_PLANNER("LazyPRM", LazyPRM),   GT_PLANNER("RRTstar", RRTstar),
        GT_PLANNER("PRMstar", PRMstar),   GT_PLANNER("LazyPRMstar", LazyPRMstar),
        GT_PLANNER("FMT", FMT),           GT_PLANNER("BFMT", BFMT),
        GT_PLANNER("LBTRRT", LBTRRT),     GT_PLANNER("TRRT", TRRT),
        GT_PLANNER("BiTRRT", BiTRRT),     GT_PLANNER("SPARS", SPARS),
        GT_PLANNER("SPARStwo", SPARStwo),
#undef GT_PLANNER
    };
    return r;
}

static std::vector<std::string> plannerNames() {
    std::vector<std::string> out;
    for (const auto &p : registry()) out.push_back(p.first);
    return out;
}

static std::string join(const std::vector<std::string> &v) {
    std::ostringstream s;
    for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
    return s.str();
}

static const Factory &factory(const std::string &name) {
    for (const auto &p : registry())
        if (p.first == name) return p.second;
    throw std::invalid_argument("unknown planner '" + name + "' (known: " + join(plannerNames()) + ")");
}

// CPU time of the calling thread: on a shared machine it is what the code costs, while wall
// time also counts the other processes' turns.
static double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// When path simplification stops. Its passes repeat while the path still improves (a bounded
// number of them) or until this condition fires; a wall-clock limit made the result depend on
// the machine's load (a pass cut short leaves other waypoints: thesis B1, one seed, a 3 ms budget
// and three busy processes gave 7 or 8 waypoints), so the condition counts how often it is asked,
// which the same path and seed repeat, and keeps the time budget only as a backstop in this
// thread's CPU time, which other processes do not use up.
static ob::PlannerTerminationCondition simplifyCondition(double cpu_budget) {
    constexpr long max_polls = 20000;
    auto polls = std::make_shared<long>(0);
    const double start = threadCpuSeconds();
    // the thread's CPU clock is a system call: read it every 64th poll
    return ob::PlannerTerminationCondition([polls, start, cpu_budget] {
        return ++*polls > max_polls || ((*polls & 63) == 0 && threadCpuSeconds() - start > cpu_budget);
    });
}

// ---------------------------------------------------------------------------------------------
// numpy helpers
static gt::Iso isoFrom(const py::array_t<double, py::array::c_style | py::array::forcecast> &a) {
    if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) throw std::invalid_argument("expected a 4x4 matrix");
    gt::Iso t = gt::Iso::Identity();
    auto r = a.unchecked<2>();
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j) t.matrix()(i, j) = r(i, j);
    return t;
}

static gt::Iso isoAt(const py::detail::unchecked_reference<double, 3> &r, py::ssize_t k) {
    gt::Iso t = gt::Iso::Identity();
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j) t.matrix()(i, j) = r(k, i, j);
    return t;
}

using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;

static void requireShape(const Arr &a, std::vector<py::ssize_t> shape, const char *what) {
    bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
    for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || a.shape(i) == shape[i];
    if (!ok) throw std::invalid_argument(std::string(what) + ": wrong array shape");
}

static std::vector<double> toVec(const Arr &a, int n, const char *what) {
    if (a.ndim() != 1 || a.shape(0) != n)
        throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(n) + " joint values");
    return std::vector<double>(a.data(), a.data() + n);
}

// ---------------------------------------------------------------------------------------------
// Checker exposed to Python.
class PyChecker {
public:
    PyChecker(const std::vector<int> &parents, const Arr &origins, const Arr &axes, const std::vector<int> &q_index,
              const std::vector<bool> &prismatic, const std::vector<int> &sphere_links, const Arr &sphere_centers,
              const Arr &sphere_radii, int dof, const Arr &base) {
        const auto L = static_cast<py::ssize_t>(parents.size());
        requireShape(origins, {L, 4, 4}, "origins");
        requireShape(axes, {L, 3}, "axes");
        if ((py::ssize_t)q_index.size() != L || (py::ssize_t)prismatic.size() != L)
            throw std::invalid_argument("q_index/prismatic: one entry per link");
        const auto S = static_cast<py::ssize_t>(sphere_links.size());
        requireShape(sphere_centers, {S, 3}, "sphere_centers");
        requireShape(sphere_radii, {S}, "sphere_radii");
        auto o = origins.unchecked<3>();
        auto ax = axes.unchecked<2>();
        std::vector<gt::Link> links(L);
        for (py::ssize_t i = 0; i < L; ++i) {
            links[i].parent = parents[i];
            links[i].origin = isoAt(o, i);
            links[i].axis = gt::Vec3(ax(i, 0), ax(i, 1), ax(i, 2)).normalized();
            links[i].q_index = q_index[i];
            links[i].prismatic = prismatic[i];
        }
        auto c = sphere_centers.unchecked<2>();
        auto r = sphere_radii.unchecked<1>();
        std::vector<gt::Sphere> spheres(S);
        for (py::ssize_t i = 0; i < S; ++i) spheres[i] = {sphere_links[i], gt::Vec3(c(i, 0), c(i, 1), c(i, 2)), r(i)};
        impl = std::make_shared<gt::RobotChecker>(std::move(links), std::move(spheres), dof, isoFrom(base));
    }

    std::shared_ptr<gt::RobotChecker> impl;
};

static py::array_t<bool> checkMany(const PyChecker &c, const Arr &q) {
    const int dof = c.impl->dof();
    requireShape(q, {-1, dof}, "states");
    const auto n = q.shape(0);
    py::array_t<bool> out(n);
    auto o = out.mutable_unchecked<1>();
    const double *d = q.data();
    for (py::ssize_t i = 0; i < n; ++i) o(i) = c.impl->isValid(d + i * dof);
    return out;
}

static py::array_t<int> classifyMany(const PyChecker &c, const Arr &q, bool broad_phase) {
    const int dof = c.impl->dof();
    requireShape(q, {-1, dof}, "states");
    const auto n = q.shape(0);
    py::array_t<int> out(n);
    auto o = out.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i)
        o(i) = broad_phase ? c.impl->classify(q.data() + i * dof) : c.impl->classifyBrute(q.data() + i * dof);
    return out;
}

static py::array_t<double> forwardFrames(const PyChecker &c, const Arr &q) {
    auto v = toVec(q, c.impl->dof(), "q");
    std::vector<gt::Iso> frames;
    c.impl->forward(v.data(), frames);
    py::array_t<double> out({(py::ssize_t)frames.size(), (py::ssize_t)4, (py::ssize_t)4});
    auto o = out.mutable_unchecked<3>();
    for (std::size_t k = 0; k < frames.size(); ++k)
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) o(k, i, j) = frames[k].matrix()(i, j);
    return out;
}

static py::array_t<double> sphereCenters(const PyChecker &c, const Arr &q) {
    auto v = toVec(q, c.impl->dof(), "q");
    std::vector<gt::Iso> frames;
    c.impl->forward(v.data(), frames);
    const auto &sp = c.impl->spheres();
    py::array_t<double> out({(py::ssize_t)sp.size(), (py::ssize_t)3});
    auto o = out.mutable_unchecked<2>();
    for (std::size_t k = 0; k < sp.size(); ++k) {
        gt::Vec3 w = frames[sp[k].link] * sp[k].center;
        for (int i = 0; i < 3; ++i) o(k, i) = w[i];
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Planning.
class Validity : public ob::StateValidityChecker {
public:
    Validity(const ob::SpaceInformationPtr &si, std::shared_ptr<gt::RobotChecker> c)
        : ob::StateValidityChecker(si), c_(std::move(c)) {}
    bool isValid(const ob::State *s) const override {
        return c_->isValid(s->as<ob::RealVectorStateSpace::StateType>()->values);
    }

private:
    std::shared_ptr<gt::RobotChecker> c_;
};

static ob::SpaceInformationPtr makeSpace(const std::shared_ptr<gt::RobotChecker> &c, double lvsf) {
    const int dof = c->dof();
    auto space = std::make_shared<ob::RealVectorStateSpace>(dof);
    ob::RealVectorBounds b(dof);
    for (int i = 0; i < dof; ++i) {
        b.setLow(i, c->lower()[i]);
        b.setHigh(i, c->upper()[i]);
    }
    space->setBounds(b);
    space->setLongestValidSegmentFraction(lvsf);
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker(std::make_shared<Validity>(si, c));
    si->setup();
    return si;
}

static std::map<std::string, std::string> defaultParams(const std::string &name) {
    auto c = std::make_shared<gt::RobotChecker>(std::vector<gt::Link>{gt::Link{}}, std::vector<gt::Sphere>{}, 1,
                                                gt::Iso::Identity());
    auto si = makeSpace(c, 0.01);
    auto planner = factory(name)(si);
    std::map<std::string, std::string> out;
    planner->params().getParams(out);
    return out;
}

// Apply name=value pairs; an unknown name or a rejected value is an error naming the valid ones.
static void applyParams(const std::string &name, const ob::PlannerPtr &planner,
                        const std::map<std::string, std::string> &params) {
    std::vector<std::string> known;
    planner->params().getParamNames(known);
    for (const auto &kv : params) {
        if (std::find(known.begin(), known.end(), kv.first) == known.end())
            throw std::invalid_argument("planner " + name + " has no parameter '" + kv.first +
                                        "' (valid: " + (known.empty() ? std::string("none") : join(known)) + ")");
        bool ok = false;
        try {
            ok = planner->params().setParam(kv.first, kv.second);
        } catch (const std::exception &) {
            ok = false;  // OMPL throws when the string does not parse as the parameter's type
        }
        if (!ok)
            throw std::invalid_argument("planner " + name + ": invalid value '" + kv.second + "' for parameter '" +
                                        kv.first + "'");
    }
}

static py::list pathToList(const og::PathGeometric &p, int dof) {
    py::list out;
    for (std::size_t i = 0; i < p.getStateCount(); ++i) {
        const double *v = p.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
        out.append(std::vector<double>(v, v + dof));
    }
    return out;
}

// A segment's dense grid: n equal steps of at most `step`, n even, so that its even states are a
// grid of at most 2 x step (the simplifier's checks) and its odd ones the rest (the final check's
// share of a segment the simplifier checked).
static int gridSteps(const double *a, const double *b, int dof, double step) {
    double d = 0;
    for (int k = 0; k < dof; ++k) d += (b[k] - a[k]) * (b[k] - a[k]);
    return 2 * std::max(1, static_cast<int>(std::ceil(std::sqrt(d) / (2 * step))));
}

// Grid states k = offset + stride * j strictly between a and b (0 < k < n), checked in bisection
// order (as OMPL's DiscreteMotionValidator does): a blocked segment is usually blocked somewhere
// in its middle, which this finds in a few checks.
static bool interiorValid(const gt::RobotChecker &c, const double *a, const double *b, int dof, int n, int stride,
                          int offset, std::vector<double> &q) {
    const int first = offset > 0 ? 0 : 1;             // j range with 0 < offset + stride * j < n
    const int last = (n - 1 - offset) / stride;
    if (last < first) return true;
    q.resize(dof);
    std::vector<std::pair<int, int>> todo{{first, last}};
    for (std::size_t head = 0; head < todo.size(); ++head) {
        const auto [lo, hi] = todo[head];
        const int mid = (lo + hi) / 2;
        const double t = static_cast<double>(offset + stride * mid) / n;
        for (int k = 0; k < dof; ++k) q[k] = a[k] + t * (b[k] - a[k]);
        if (!c.isValid(q.data())) return false;
        if (lo < mid) todo.emplace_back(lo, mid - 1);
        if (mid < hi) todo.emplace_back(mid + 1, hi);
    }
    return true;
}

static bool interiorValid(const gt::RobotChecker &c, const double *a, const double *b, int dof, double step,
                          std::vector<double> &q) {
    return interiorValid(c, a, b, dof, gridSteps(a, b, dof, step), 1, 0, q);
}

// A segment's end states as bytes, to recognise a segment checked before (either direction).
static std::string segmentKey(const double *a, const double *b, int dof) {
    std::string key(reinterpret_cast<const char *>(a), sizeof(double) * dof);
    key.append(reinterpret_cast<const char *>(b), sizeof(double) * dof);
    return key;
}

// Motion checks for path simplification at the dense step itself: every shortcut the simplifier
// keeps is then densely valid (at OMPL's resolution shortcuts clipped corners between checks and
// failed the final check), and the segments it found valid are remembered, so the final dense
// check does not check them again.
class DenseMotionValidator : public ob::MotionValidator {
public:
    // certify: each shortcut's whole grid by RobotChecker::segmentValid (the final check then skips
    // the segments kept); otherwise its even grid states one by one (the final check adds the odd).
    DenseMotionValidator(const ob::SpaceInformationPtr &si, std::shared_ptr<gt::RobotChecker> c, double step,
                         bool certify)
        : ob::MotionValidator(si), c_(std::move(c)), step_(step), dof_(c_->dof()), certify_(certify) {}
    bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
        // OMPL's simplifier asks about the same pair of states again in later passes (reducing
        // vertices retries pairs while nothing changes): answered from memory.
        const double *a = values(s1), *b = values(s2);
        std::string key = segmentKey(a, b, dof_);
        if (valid_segments_.count(key)) return ++valid_, true;
        if (invalid_segments_.count(key)) return ++invalid_, false;
        // the even states of the dense grid (at most 2 x step apart): as coarse as the earlier
        // simplifier's checks; the final check does the odd ones of the segments kept
        const int n = gridSteps(a, b, dof_, step_);
        const bool ok = c_->isValid(b) && (certify_ ? c_->segmentValid(a, b, n) : interiorValid(*c_, a, b, dof_, n, 2, 0, q_));
        if (ok) {
            valid_segments_.insert(std::move(key));
            ++valid_;
        } else {
            invalid_segments_.insert(std::move(key));
            ++invalid_;
        }
        return ok;
    }
    bool checkMotion(const ob::State *s1, const ob::State *s2, std::pair<ob::State *, double> &last) const override {
        // in order from s1: the last valid state is the one before the first invalid one
        const double *a = values(s1), *b = values(s2);
        const int n = gridSteps(a, b, dof_, step_);
        q_.resize(dof_);
        for (int i = 2; i <= n; i += 2) {
            const double t = static_cast<double>(i) / n;
            for (int k = 0; k < dof_; ++k) q_[k] = a[k] + t * (b[k] - a[k]);
            if (!c_->isValid(q_.data())) {
                last.second = static_cast<double>(i - 2) / n;
                if (last.first != nullptr) si_->getStateSpace()->interpolate(s1, s2, last.second, last.first);
                ++invalid_;
                return false;
            }
        }
        ++valid_;
        return true;
    }
    // Whether the motion a -> b (or b -> a) was checked valid on the even states of its grid.
    bool known(const double *a, const double *b) const {
        return valid_segments_.count(segmentKey(a, b, dof_)) > 0 || valid_segments_.count(segmentKey(b, a, dof_)) > 0;
    }
    double step() const { return step_; }
    bool certifies() const { return certify_; }

private:
    static const double *values(const ob::State *s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }
    std::shared_ptr<gt::RobotChecker> c_;
    double step_;
    int dof_;
    bool certify_;
    mutable std::vector<double> q_;
    mutable std::set<std::string> valid_segments_, invalid_segments_;
};

// Every state of `p` and every state of each segment's dense grid (steps of at most `step`, L2,
// radians) valid; of the segments the simplifier checked (`known`), only the grid states it did
// not check (none when it certified them whole). `certify`: segments by segmentValid.
static bool denseValid(const gt::RobotChecker &c, const og::PathGeometric &p, int dof, double step,
                       const DenseMotionValidator *known = nullptr, bool certify = false) {
    std::vector<double> q(dof);
    const std::size_t n = p.getStateCount();
    if (n == 0) return false;
    for (std::size_t i = 0; i < n; ++i) {
        const double *a = p.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
        if (!c.isValid(a)) return false;
        if (i + 1 == n) break;
        const double *b = p.getState(i + 1)->as<ob::RealVectorStateSpace::StateType>()->values;
        const int steps = gridSteps(a, b, dof, step);
        if (known != nullptr && known->step() == step && known->known(a, b)) {
            if (known->certifies()) continue;  // its whole grid was certified
            // the simplifier checked the even grid states (the grid is symmetric: a -> b or b -> a)
            if (!interiorValid(c, a, b, dof, steps, 2, 1, q)) return false;
            continue;
        }
        if (certify ? !c.segmentValid(a, b, steps) : !interiorValid(c, a, b, dof, steps, 1, 0, q)) return false;
    }
    return true;
}

// Wall time and validity checks of each named stage of a planning call, for the breakdown.
class StageLog {
public:
    explicit StageLog(const gt::RobotChecker &c) : c_(c) {}
    void begin(const std::string &name) {
        name_ = name;
        t0_ = std::chrono::steady_clock::now();
        cpu0_ = threadCpuSeconds();
        k0_ = c_.checks();
    }
    void end() {
        add(name_, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(), c_.checks() - k0_,
            threadCpuSeconds() - cpu0_);
    }
    void add(const std::string &name, double seconds, unsigned long long checks, double cpu_seconds) {
        auto &e = entries_[name];
        e.seconds += seconds;
        e.checks += checks;
        e.cpu += cpu_seconds;
    }
    // {stage: {"seconds": wall, "cpu_seconds": this thread's CPU time, "checks": validity checks}}
    py::dict toDict() const {
        py::dict d;
        for (const auto &kv : entries_) {
            py::dict e;
            e["seconds"] = kv.second.seconds;
            e["cpu_seconds"] = kv.second.cpu;
            e["checks"] = kv.second.checks;
            d[py::str(kv.first)] = e;
        }
        return d;
    }

private:
    struct Entry {
        double seconds = 0, cpu = 0;
        unsigned long long checks = 0;
    };
    const gt::RobotChecker &c_;
    std::string name_;
    std::chrono::steady_clock::time_point t0_;
    double cpu0_ = 0;
    unsigned long long k0_ = 0;
    std::map<std::string, Entry> entries_;
};

// Path simplification from OMPL's PathSimplifier steps, bounded in passes like MoveIt's and
// by `ptc` in time: vertex reduction first (it often removes most of an RRT path at once), then
// shortcut passes with the goal set's closer goals, then vertex reduction of what is left.
// OMPL 1.5's simplify() also B-spline smooths and repairs and then reduces vertices again, which
// straightens most of the smoothing back out: on the UR5 thesis scenes it cost about twice the
// checks for paths of about the same length, so it is left out.
static void simplifyPath(const ob::SpaceInformationPtr &si, const ob::GoalPtr &goal, og::PathGeometric &p,
                         const ob::PlannerTerminationCondition &ptc, StageLog &log) {
    constexpr int kMaxPasses = 5;
    if (p.getStateCount() < 3) return;
    og::PathSimplifier ps(si, goal);
    log.begin("reduce_vertices");
    bool more = ps.reduceVertices(p);
    ps.collapseCloseVertices(p);
    for (int pass = 0; more && !ptc && ++pass <= kMaxPasses;) more = ps.reduceVertices(p);
    log.end();
    log.begin("shortcut");
    more = true;
    for (int pass = 0; more && !ptc && ++pass <= kMaxPasses;) {
        const bool shortcut = ps.shortcutPath(p);
        const bool better_goal = ps.findBetterGoal(p, ptc);
        more = shortcut || better_goal;
    }
    log.end();
    log.begin("reduce_vertices");
    more = ps.reduceVertices(p);
    for (int pass = 0; more && !ptc && ++pass <= kMaxPasses;) more = ps.reduceVertices(p);
    log.end();
}

static py::dict plan(const PyChecker &checker, const std::string &name, const Arr &start_a, const Arr &goals_a,
                     const std::map<std::string, std::string> &params, double time_limit, long long seed,
                     double lvsf, bool simplify, double simplify_time, double dense_step, double goal_threshold,
                     const std::string &objective, bool dense_shortcuts, bool certify) {
    const auto call_start = std::chrono::steady_clock::now();
    const double call_cpu_start = threadCpuSeconds();
    const auto &c = checker.impl;
    const int dof = c->dof();
    auto start = toVec(start_a, dof, "start");
    requireShape(goals_a, {-1, dof}, "goals");
    if (goals_a.shape(0) < 1) throw std::invalid_argument("at least one goal state is needed");
    if (time_limit <= 0) throw std::invalid_argument("time limit must be positive");
    if (lvsf <= 0 || lvsf > 1) throw std::invalid_argument("longest_valid_segment_fraction must be in (0, 1]");
    if (!objective.empty() && objective != "path_length")
        throw std::invalid_argument("objective must be '' (none) or 'path_length', got '" + objective + "'");
    const Factory &make = factory(name);

    py::dict out;
    out["planner"] = name;
    py::list reasons;
    if (!c->withinLimits(start.data())) reasons.append("start violates the joint limits");
    else if (!c->isValid(start.data())) reasons.append("start state is in collision or violates the constraint");
    int valid_goals = 0;
    for (py::ssize_t g = 0; g < goals_a.shape(0); ++g)
        if (c->isValid(goals_a.data() + g * dof)) ++valid_goals;
    if (valid_goals == 0) reasons.append("no goal state is valid");
    if (py::len(reasons) > 0) {
        out["status"] = "Invalid start or goal";
        out["solved"] = false;
        out["exact"] = false;
        out["reason"] = py::str("; ").attr("join")(reasons);
        return out;
    }

    if (seed >= 0) {
        // setSeed after the first RNG exists prints an error but still re-seeds the generator,
        // which makes a fresh planner repeat its samples; silence that message.
        const auto level = ompl::msg::getLogLevel();
        ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
        // OMPL rejects seed 0, so seed k plans with OMPL seed k + 1 (one OMPL seed per seed).
        ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed + 1));
        ompl::msg::setLogLevel(level);
    }
    c->resetChecks();
    StageLog stages(*c);
    stages.begin("setup");
    const auto space_t0 = std::chrono::steady_clock::now();
    const double space_cpu0 = threadCpuSeconds();
    auto si = makeSpace(c, lvsf);
    // part of "setup": the state space and its default projection (random, sampled bounds)
    stages.add("setup_space", std::chrono::duration<double>(std::chrono::steady_clock::now() - space_t0).count(), 0,
               threadCpuSeconds() - space_cpu0);
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<> s(si->getStateSpace());
    for (int k = 0; k < dof; ++k) s[k] = start[k];
    pdef->addStartState(s);
    auto goal = std::make_shared<ob::GoalStates>(si);
    for (py::ssize_t g = 0; g < goals_a.shape(0); ++g) {
        if (!c->isValid(goals_a.data() + g * dof)) continue;
        ob::ScopedState<> gs(si->getStateSpace());
        for (int k = 0; k < dof; ++k) gs[k] = goals_a.data()[g * dof + k];
        goal->addState(gs);
    }
    goal->setThreshold(goal_threshold);
    pdef->setGoal(goal);
    // MoveIt gives every planner a path-length objective when none is configured
    // (ModelBasedPlanningContext::useConfig), with OMPL's default cost threshold 0, which no path
    // reaches: PRM and LazyPRM then keep improving until the time limit, where without an objective
    // they stop at their first solution.
    if (objective == "path_length")
        pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));

    ob::PlannerPtr planner = make(si);
    applyParams(name, planner, params);
    planner->setProblemDefinition(pdef);

    ob::PlannerStatus status;
    double solve_time = 0.0;
    {
        py::gil_scoped_release release;
        const auto t0 = std::chrono::steady_clock::now();
        planner->setup();
        stages.end();
        stages.begin("solve");
        status = planner->solve(ob::timedPlannerTerminationCondition(time_limit));
        stages.end();
        solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    out["status"] = status.asString();
    out["solve_time"] = solve_time;
    const bool exact = status == ob::PlannerStatus::EXACT_SOLUTION;
    out["exact"] = exact;
    out["solved"] = exact;
    out["checks_solve"] = c->checks();
    stages.begin("report");  // the planner's statistics: its graph, parameters, progress counters
    {
        ob::PlannerData pd(si);
        planner->getPlannerData(pd);
        out["graph_states"] = pd.numVertices();
        out["graph_motions"] = pd.numEdges();
    }
    std::map<std::string, std::string> used;
    planner->params().getParams(used);
    out["params"] = used;
    // The planner's own progress counters at the end (e.g. LazyPRM's milestone and edge counts,
    // which PlannerData does not show: it lists only vertices that have an edge).
    {
        std::map<std::string, std::string> progress;
        for (const auto &kv : planner->getPlannerProgressProperties()) progress[kv.first] = kv.second();
        out["progress"] = progress;
    }
    stages.end();
    if (!pdef->hasSolution()) {
        out["reason"] = "no solution within the time limit (" + status.asString() + ")";
        return out;
    }
    auto raw = *pdef->getSolutionPath()->as<og::PathGeometric>();
    out["raw_path"] = pathToList(raw, dof);
    out["raw_length"] = raw.length();
    out["raw_states"] = raw.getStateCount();
    out["approximate_difference"] = pdef->getSolutionDifference();
    if (!exact) {
        out["reason"] = "only an approximate solution was found (" + status.asString() + ")";
        return out;
    }
    og::PathGeometric final_path = raw;
    double simplify_s = 0.0;
    bool simplified_used = false;
    bool dense_ok = false;
    std::string note;
    if (simplify) {
        py::gil_scoped_release release;
        const auto t0 = std::chrono::steady_clock::now();
        og::PathGeometric p = raw;
        // Shortcuts are checked at the dense step (DenseMotionValidator): at the planning
        // resolution they often cut a corner between two checks and failed the final dense
        // check; now what the simplifier keeps is densely valid, and the final check skips the
        // segments it already checked. dense_shortcuts=false is the earlier set-up, kept as the
        // benchmark's baseline: OMPL's checks at twice the dense step, then every segment again.
        std::shared_ptr<DenseMotionValidator> dense_mv;
        if (dense_shortcuts) {
            dense_mv = std::make_shared<DenseMotionValidator>(si, c, dense_step, certify);
            si->setMotionValidator(dense_mv);
        } else {
            auto space = si->getStateSpace();
            space->setLongestValidSegmentFraction(
                std::min(lvsf, std::max(1e-6, 2.0 * dense_step / space->getMaximumExtent())));
            space->setup();
        }
        simplifyPath(si, pdef->getGoal(), p, simplifyCondition(simplify_time), stages);
        simplify_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        // OMPL 1.5's simplifier can return a path failing its own check: keep the raw path then.
        stages.begin("final_check");
        if (dense_shortcuts ? denseValid(*c, p, dof, dense_step, dense_mv.get(), certify)
                      : p.check() && denseValid(*c, p, dof, dense_step)) {
            final_path = p;
            simplified_used = true;
            dense_ok = true;  // just validated densely
        } else {
            note = "simplified path failed re-validation; raw path kept";
        }
        stages.end();
    }
    if (!simplified_used) {
        stages.begin("final_check_raw");
        dense_ok = denseValid(*c, final_path, dof, dense_step, nullptr, certify && dense_shortcuts);
        stages.end();
    }
    stages.begin("result");  // the paths and their measures into the result
    out["simplify_time"] = simplify_s;
    out["simplified"] = simplified_used;
    if (!dense_ok)
        note = note.empty() ? "path failed dense re-validation"
                            : "simplified path failed re-validation and the raw path fails the dense check";
    out["dense_valid"] = dense_ok;
    out["path"] = pathToList(final_path, dof);
    out["length"] = final_path.length();
    out["smoothness"] = final_path.smoothness();
    out["checks_total"] = c->checks();
    out["note"] = note;
    if (!dense_ok) {
        out["solved"] = false;
        out["reason"] = note;
    }
    stages.end();
    // The whole call: setup, solve, simplification, dense check and the conversion to Python.
    stages.add("call", std::chrono::duration<double>(std::chrono::steady_clock::now() - call_start).count(),
               c->checks(), threadCpuSeconds() - call_cpu_start);
    out["stages"] = stages.toDict();
    return out;
}

PYBIND11_MODULE(_ompl, m) {
    m.doc() = "OMPL planners (all 23 of the thesis's study) and a sphere-robot validity checker";
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    m.attr("OMPL_VERSION") = OMPL_VERSION;

    py::class_<PyChecker>(m, "Checker")
        .def(py::init<const std::vector<int> &, const Arr &, const Arr &, const std::vector<int> &,
                      const std::vector<bool> &, const std::vector<int> &, const Arr &, const Arr &, int, const Arr &>(),
             py::arg("parents"), py::arg("origins"), py::arg("axes"), py::arg("q_index"), py::arg("prismatic"),
             py::arg("sphere_links"), py::arg("sphere_centers"), py::arg("sphere_radii"), py::arg("dof"),
             py::arg("base"))
        .def_property_readonly("dof", [](const PyChecker &c) { return c.impl->dof(); })
        .def_property_readonly("num_spheres", [](const PyChecker &c) { return c.impl->numSpheres(); })
        .def_property_readonly("num_groups", [](const PyChecker &c) { return c.impl->numGroups(); })
        .def_property_readonly("num_self_sphere_pairs", [](const PyChecker &c) { return c.impl->numSelfSpherePairs(); })
        .def_property_readonly("checks", [](const PyChecker &c) { return c.impl->checks(); })
        .def("set_limits", [](PyChecker &c, const std::vector<double> &lo, const std::vector<double> &hi) {
            c.impl->setLimits(lo, hi);
        })
        .def("set_boxes", [](PyChecker &c, const Arr &poses, const Arr &half) {
            requireShape(poses, {-1, 4, 4}, "box poses");
            requireShape(half, {poses.shape(0), 3}, "box half extents");
            auto p = poses.unchecked<3>();
            auto h = half.unchecked<2>();
            std::vector<gt::Box> b(poses.shape(0));
            for (py::ssize_t i = 0; i < poses.shape(0); ++i) {
                b[i].pose = isoAt(p, i);
                b[i].half = gt::Vec3(h(i, 0), h(i, 1), h(i, 2));
            }
            c.impl->setBoxes(std::move(b));
        })
        .def("set_cylinders", [](PyChecker &c, const Arr &poses, const Arr &radius, const Arr &half_length) {
            requireShape(poses, {-1, 4, 4}, "cylinder poses");
            requireShape(radius, {poses.shape(0)}, "cylinder radii");
            requireShape(half_length, {poses.shape(0)}, "cylinder half lengths");
            auto p = poses.unchecked<3>();
            std::vector<gt::Cylinder> cy(poses.shape(0));
            for (py::ssize_t i = 0; i < poses.shape(0); ++i) {
                cy[i].pose = isoAt(p, i);
                cy[i].radius = radius.data()[i];
                cy[i].half_length = half_length.data()[i];
            }
            c.impl->setCylinders(std::move(cy));
        })
        .def("set_spheres", [](PyChecker &c, const Arr &centers, const Arr &radii) {
            requireShape(centers, {-1, 3}, "sphere centres");
            requireShape(radii, {centers.shape(0)}, "sphere radii");
            std::vector<gt::Ball> b(centers.shape(0));
            for (py::ssize_t i = 0; i < centers.shape(0); ++i)
                b[i] = {gt::Vec3(centers.data()[3 * i], centers.data()[3 * i + 1], centers.data()[3 * i + 2]),
                        radii.data()[i]};
            c.impl->setBalls(std::move(b));
        })
        .def("set_self_pairs", [](PyChecker &c, const std::vector<std::pair<int, int>> &p) { c.impl->setSelfPairs(p); })
        .def("set_padding", [](PyChecker &c, double p) { c.impl->setPadding(p); })
        .def("set_orientation_constraint",
             [](PyChecker &c, int link, const Arr &offset, const std::vector<double> &axis,
                const std::vector<double> &dir, double max_angle) {
                 if (axis.size() != 3 || dir.size() != 3) throw std::invalid_argument("axis/direction: 3 values");
                 c.impl->setOrientationConstraint(link, isoFrom(offset), gt::Vec3(axis[0], axis[1], axis[2]),
                                                  gt::Vec3(dir[0], dir[1], dir[2]), max_angle);
             })
        .def("clear_orientation_constraint", [](PyChecker &c) { c.impl->clearOrientationConstraint(); })
        .def("is_valid", [](const PyChecker &c, const Arr &q) {
            auto v = toVec(q, c.impl->dof(), "q");
            return c.impl->isValid(v.data());
        })
        .def("classify", [](const PyChecker &c, const Arr &q) {
            auto v = toVec(q, c.impl->dof(), "q");
            return c.impl->classify(v.data());
        })
        .def("check_many", &checkMany, "Validity of each row of an (N, dof) array")
        .def("path_valid", [](const PyChecker &c, const Arr &path, double step) {
            // The final-path check of plan(): every waypoint and every state at joint steps of at
            // most `step` between them is valid.
            const int dof = c.impl->dof();
            requireShape(path, {-1, dof}, "path");
            if (step <= 0) throw std::invalid_argument("step must be positive");
            const auto n = path.shape(0);
            if (n == 0) return false;
            std::vector<double> q;
            for (py::ssize_t i = 0; i < n; ++i) {
                if (!c.impl->isValid(path.data() + i * dof)) return false;
                if (i + 1 < n && !interiorValid(*c.impl, path.data() + i * dof, path.data() + (i + 1) * dof, dof, step, q))
                    return false;
            }
            return true;
        }, py::arg("path"), py::arg("step") = 0.005,
             "Whether every state at joint steps of at most `step` along the polyline is valid")
        .def("segment_valid", [](const PyChecker &c, const Arr &a, const Arr &b, double step, bool certify) {
            // One segment's dense grid as the planner's final check sees it: both ends and every
            // state at steps of at most `step` between them (an even number of equal steps).
            // certify=True certifies stretches (RobotChecker::segmentValid), False checks each state.
            const int dof = c.impl->dof();
            auto va = toVec(a, dof, "a"), vb = toVec(b, dof, "b");
            if (step <= 0) throw std::invalid_argument("step must be positive");
            if (!c.impl->isValid(va.data()) || !c.impl->isValid(vb.data())) return false;
            const int n = gridSteps(va.data(), vb.data(), dof, step);
            std::vector<double> q;
            return certify ? c.impl->segmentValid(va.data(), vb.data(), n)
                           : interiorValid(*c.impl, va.data(), vb.data(), dof, n, 1, 0, q);
        }, py::arg("a"), py::arg("b"), py::arg("step") = 0.005, py::arg("certify") = true)
        .def("classify_many", &classifyMany, py::arg("states"), py::arg("broad_phase") = true,
             "Reason flags (0 valid, 1 limits, 2 environment, 4 self, 8 constraint); broad_phase=False tests "
             "every sphere without the bounding spheres (the reference the planners' checker must match)")
        .def("forward", &forwardFrames, "World frames of every link, (L, 4, 4)")
        .def("sphere_centers", &sphereCenters, "World centres of the collision spheres, (S, 3)")
        .def("timed_checks", [](const PyChecker &c, const Arr &q) {
            // Checks/s on the given states, measured in C++ (no Python overhead per call).
            const int dof = c.impl->dof();
            requireShape(q, {-1, dof}, "states");
            const auto n = q.shape(0);
            int valid = 0;
            const double c0 = threadCpuSeconds();
            const auto t0 = std::chrono::steady_clock::now();
            for (py::ssize_t i = 0; i < n; ++i) valid += c.impl->isValid(q.data() + i * dof);
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            return py::make_tuple(s, valid, threadCpuSeconds() - c0);
        }, "(wall seconds, number valid, CPU seconds of this thread) for checking every row");

    m.def("planner_names", &plannerNames, "The 23 planners, in the thesis's order");
    m.def("planner_params", &defaultParams, py::arg("planner"),
          "OMPL parameter names of a planner with their default values (as strings)");
    m.def("plan", &plan, py::arg("checker"), py::arg("planner"), py::arg("start"), py::arg("goals"),
          py::arg("params") = std::map<std::string, std::string>{}, py::arg("time_limit") = 5.0,
          py::arg("seed") = -1, py::arg("longest_valid_segment_fraction") = 0.005, py::arg("simplify") = true,
          py::arg("simplify_time") = 1.0, py::arg("dense_step") = 0.005, py::arg("goal_threshold") = 1e-6,
          py::arg("objective") = std::string(), py::arg("dense_shortcuts") = true, py::arg("certify") = true);
    m.def("_abort", []() { std::abort(); }, "Abort the process (to test crash isolation)");
}
