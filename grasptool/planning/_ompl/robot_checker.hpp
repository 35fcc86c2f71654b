// Robot-as-spheres validity checking: forward kinematics of a URDF-style kinematic tree,
// sphere-vs-primitive obstacle tests, self-collision between listed link pairs and an
// optional tool orientation constraint. Kept free of OMPL so it can be tested on its own.
//
// A check runs the cheapest tests first and stops at the first contact: joint limits, the
// orientation constraint, then per link a bounding sphere against each obstacle (world AABB,
// then shape), bounding spheres of small groups of the link's spheres, and only for what those
// touch the spheres themselves. Self-collision pairs use the same two bound levels. The bounds
// are conservative, so the verdict equals the brute-force test of every sphere (classifyBrute,
// kept as the reference).
#pragma once

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace gt {

using Iso = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// One link of the tree. Its frame is parent_frame * origin * motion(axis, q[q_index]).
struct Link {
    int parent = -1;          // index of the parent link (-1: root, placed at the base pose)
    Iso origin = Iso::Identity();
    Vec3 axis = Vec3::UnitZ();
    int q_index = -1;         // -1 for a fixed joint
    bool prismatic = false;
};

struct Sphere {
    int link;
    Vec3 center;  // in the link frame
    double radius;
};

struct Box {
    Iso pose;      // world pose of the box centre
    Vec3 half;     // half extents
    Iso inv = Iso::Identity();  // filled by setBoxes (world -> box frame)
};

struct Cylinder {
    Iso pose;      // world pose of the centre, axis = local z
    double radius;
    double half_length;
    Iso inv = Iso::Identity();  // filled by setCylinders
};

struct Ball {
    Vec3 center;
    double radius;
};

// An obstacle of any kind, with its world AABB for a cheap first rejection.
struct Obstacle {
    enum Kind { BALL, BOX, CYLINDER } kind;
    Iso inv = Iso::Identity();  // world -> obstacle frame (boxes, cylinders)
    Vec3 center = Vec3::Zero(); // balls
    Vec3 half = Vec3::Zero();   // boxes
    double radius = 0, half_length = 0;
    Vec3 lo, hi;                // world AABB of the shape
    double volume = 0;          // bigger obstacles are tested first: they are hit more often
};

class RobotChecker {
public:
    // Spheres per group: a group's bounding sphere is tested before its members.
    static constexpr int kGroupSize = 4;

    RobotChecker(std::vector<Link> links, std::vector<Sphere> spheres, int dof, Iso base)
        : links_(std::move(links)), spheres_(std::move(spheres)), dof_(dof), base_(base) {
        for (std::size_t i = 0; i < links_.size(); ++i) {
            const Link &l = links_[i];
            if (l.parent >= static_cast<int>(i))
                throw std::invalid_argument("links must be in topological order (parent before child)");
            if (l.q_index >= dof_) throw std::invalid_argument("joint index out of range");
        }
        for (const auto &s : spheres_)
            if (s.link < 0 || s.link >= static_cast<int>(links_.size()))
                throw std::invalid_argument("sphere refers to an unknown link");
        lower_.assign(dof_, -M_PI);
        upper_.assign(dof_, M_PI);
        frames_.resize(links_.size());
        const std::size_t L = links_.size();
        first_.assign(L, 0);
        count_.assign(L, 0);
        for (std::size_t i = 0; i < spheres_.size(); ++i) {
            const int l = spheres_[i].link;
            if (count_[l] == 0) first_[l] = static_cast<int>(i);
            else if (first_[l] + count_[l] != static_cast<int>(i))
                throw std::invalid_argument("the spheres of a link must be listed together");
            ++count_[l];
        }
        // Links that never move (the base and what is fixed to it) are not tested against the
        // scene: the robot stands on it.
        moving_.assign(L, false);
        for (std::size_t l = 0; l < L; ++l)
            moving_[l] = links_[l].q_index >= 0 || (links_[l].parent >= 0 && moving_[links_[l].parent]);
        buildGroups();
        // Distal links first: they sweep the most space, so a colliding state stops earliest.
        for (int l = static_cast<int>(L) - 1; l >= 0; --l)
            if (count_[l] > 0 && moving_[l]) env_links_.push_back(l);
        stamp_.assign(L, 0);
    }

    int dof() const { return dof_; }
    std::size_t numLinks() const { return links_.size(); }
    std::size_t numSpheres() const { return spheres_.size(); }
    std::size_t numGroups() const { return groups_.size(); }

    void setLimits(const std::vector<double> &lo, const std::vector<double> &hi) {
        if (static_cast<int>(lo.size()) != dof_ || static_cast<int>(hi.size()) != dof_)
            throw std::invalid_argument("limits must have one value per joint");
        lower_ = lo;
        upper_ = hi;
    }
    const std::vector<double> &lower() const { return lower_; }
    const std::vector<double> &upper() const { return upper_; }

    void setBoxes(std::vector<Box> b) {
        for (auto &x : b) x.inv = x.pose.inverse(Eigen::Isometry);
        boxes_ = std::move(b);
        rebuildObstacles();
    }
    void setCylinders(std::vector<Cylinder> c) {
        for (auto &x : c) x.inv = x.pose.inverse(Eigen::Isometry);
        cylinders_ = std::move(c);
        rebuildObstacles();
    }
    void setBalls(std::vector<Ball> b) {
        balls_ = std::move(b);
        rebuildObstacles();
    }
    // Pairs of links whose spheres are tested against each other (all pairs minus the allowed ones).
    void setSelfPairs(const std::vector<std::pair<int, int>> &pairs) {
        self_pairs_.clear();
        for (auto p : pairs) {
            if (p.first < 0 || p.second < 0 || p.first >= (int)links_.size() || p.second >= (int)links_.size())
                throw std::invalid_argument("self-collision pair refers to an unknown link");
            if (count_[p.first] > 0 && count_[p.second] > 0) self_pairs_.push_back(p);
        }
    }
    std::size_t numSelfSpherePairs() const {
        std::size_t n = 0;
        for (auto p : self_pairs_) n += static_cast<std::size_t>(count_[p.first]) * count_[p.second];
        return n;
    }
    void setPadding(double p) { padding_ = p; }
    // The axis `local_axis` of link `link` (after `offset`) must stay within `max_angle` of `world_dir`.
    void setOrientationConstraint(int link, const Iso &offset, const Vec3 &local_axis, const Vec3 &world_dir,
                                  double max_angle) {
        if (link < 0 || link >= (int)links_.size()) throw std::invalid_argument("constraint link unknown");
        c_link_ = link;
        c_offset_ = offset;
        c_axis_ = local_axis.normalized();
        c_dir_ = world_dir.normalized();
        c_cos_ = std::cos(max_angle);
    }
    void clearOrientationConstraint() { c_link_ = -1; }

    // Frames of every link for joint vector q (length dof).
    void forward(const double *q, std::vector<Iso> &frames) const {
        frames.resize(links_.size());
        for (std::size_t i = 0; i < links_.size(); ++i) {
            const Link &l = links_[i];
            const Iso &p = l.parent < 0 ? base_ : frames[l.parent];
            Iso &t = frames[i];
            t.linear().noalias() = p.linear() * l.origin.linear();
            t.translation().noalias() = p.linear() * l.origin.translation();
            t.translation() += p.translation();
            if (l.q_index < 0) continue;
            const double v = q[l.q_index];
            if (l.prismatic) {
                t.translation().noalias() += t.linear() * (l.axis * v);
            } else if (l.axis == Vec3::UnitZ()) {
                // URDF joints are mostly about z: rotating two columns is all R * Rz(v) needs.
                const double c = std::cos(v), s = std::sin(v);
                const Vec3 c0 = t.linear().col(0), c1 = t.linear().col(1);
                t.linear().col(0) = c * c0 + s * c1;
                t.linear().col(1) = c * c1 - s * c0;
            } else {
                t.linear() = t.linear() * Eigen::AngleAxisd(v, l.axis).toRotationMatrix();
            }
        }
    }

    bool withinLimits(const double *q) const {
        for (int i = 0; i < dof_; ++i)
            if (q[i] < lower_[i] || q[i] > upper_[i]) return false;
        return true;
    }

    // Bit flags of isValid's verdict (0 = valid).
    enum Reason { OK = 0, LIMITS = 1, ENVIRONMENT = 2, SELF = 4, CONSTRAINT = 8 };

    // The verdict with the bounding-sphere broad phase (what the planners use).
    int classify(const double *q) const {
        ++checks_;
        if (!withinLimits(q)) return LIMITS;
        forward(q, frames_);
        if (!constraintOk()) return CONSTRAINT;
        ++epoch_;
        for (int l : sphere_links_) bound_w_[l] = frames_[l] * bound_c_[l];
        for (int l : env_links_)
            if (linkHitsEnvironment(l)) return ENVIRONMENT;
        for (const auto &p : self_pairs_)
            if (linksTouch(p.first, p.second)) return SELF;
        return OK;
    }

    // The same verdict by testing every sphere against every obstacle and every sphere pair of
    // the self-collision links (no bounds): the reference the broad phase must agree with.
    int classifyBrute(const double *q) const {
        ++checks_;
        if (!withinLimits(q)) return LIMITS;
        forward(q, frames_);
        if (!constraintOk()) return CONSTRAINT;
        std::vector<Vec3> w(spheres_.size());
        for (std::size_t k = 0; k < spheres_.size(); ++k) w[k] = frames_[spheres_[k].link] * spheres_[k].center;
        for (std::size_t k = 0; k < spheres_.size(); ++k) {
            if (!moving_[spheres_[k].link]) continue;
            for (const auto &o : obstacles_)
                if (sphereHits(o, w[k], spheres_[k].radius + padding_)) return ENVIRONMENT;
        }
        for (const auto &p : self_pairs_)
            for (int i = first_[p.first]; i < first_[p.first] + count_[p.first]; ++i)
                for (int j = first_[p.second]; j < first_[p.second] + count_[p.second]; ++j)
                    if (spheresTouch(w[i], spheres_[i].radius, w[j], spheres_[j].radius)) return SELF;
        return OK;
    }

    bool isValid(const double *q) const { return classify(q) == OK; }

    const std::vector<Sphere> &spheres() const { return spheres_; }
    unsigned long long checks() const { return checks_; }
    void resetChecks() { checks_ = 0; }

private:
    // A bounding sphere (centre in the link frame) over spheres [first, first + count) of order_.
    struct Group {
        int first, count;
        Vec3 center;
        double radius;
    };

    // Slack on bounding radii so that rounding can never make a bound miss what its members hit.
    static constexpr double kSlack = 1e-9;

    __attribute__((always_inline)) static inline bool spheresTouch(const Vec3 &a, double ra, const Vec3 &b, double rb) {
        const double r = ra + rb;
        return (a - b).squaredNorm() < r * r;
    }

    // Inlined: it is the innermost test of every check.
    __attribute__((always_inline)) static inline bool sphereHits(const Obstacle &o, const Vec3 &c, double r) {
        for (int k = 0; k < 3; ++k)
            if (c[k] + r < o.lo[k] || c[k] - r > o.hi[k]) return false;
        switch (o.kind) {
            case Obstacle::BALL: return spheresTouch(c, r, o.center, o.radius);
            case Obstacle::BOX: {
                const Vec3 p = o.inv * c;
                const Vec3 d = (p.cwiseAbs() - o.half).cwiseMax(0.0);
                return d.squaredNorm() < r * r;
            }
            case Obstacle::CYLINDER: {
                const Vec3 p = o.inv * c;
                const double radial = std::max(0.0, std::sqrt(p.x() * p.x() + p.y() * p.y()) - o.radius);
                const double axial = std::max(0.0, std::abs(p.z()) - o.half_length);
                return radial * radial + axial * axial < r * r;
            }
        }
        return true;
    }

    bool constraintOk() const {
        if (c_link_ < 0) return true;
        const Vec3 a = (frames_[c_link_] * c_offset_).linear() * c_axis_;
        return a.dot(c_dir_) >= c_cos_;
    }

    // World centres of link l's group bounds, computed at most once per check.
    void placeGroups(int l) const {
        if (stamp_[l] == epoch_) return;
        stamp_[l] = epoch_;
        const Iso &f = frames_[l];
        for (int g = gfirst_[l]; g < gfirst_[l] + gcount_[l]; ++g) gworld_[g] = f * groups_[g].center;
    }
    // World centres of group g's spheres (of link l), at most once per check.
    void placeSpheres(int l, int g) const {
        if (gstamp_[g] == epoch_) return;
        gstamp_[g] = epoch_;
        const Iso &f = frames_[l];
        for (int k = groups_[g].first; k < groups_[g].first + groups_[g].count; ++k) world_[k] = f * local_[k];
    }

    bool linkHitsEnvironment(int l) const {
        const Vec3 &bc = bound_w_[l];
        const double br = bound_r_[l] + padding_;
        for (const auto &o : obstacles_) {
            if (!sphereHits(o, bc, br)) continue;
            placeGroups(l);
            for (int g = gfirst_[l]; g < gfirst_[l] + gcount_[l]; ++g) {
                const Group &G = groups_[g];
                if (G.count > 1 && !sphereHits(o, gworld_[g], G.radius + padding_)) continue;
                placeSpheres(l, g);
                for (int k = G.first; k < G.first + G.count; ++k)
                    if (sphereHits(o, world_[k], radius_[k] + padding_)) return true;
            }
        }
        return false;
    }

    bool linksTouch(int a, int b) const {
        const Vec3 &ca = bound_w_[a], &cb = bound_w_[b];
        if (!spheresTouch(ca, bound_r_[a], cb, bound_r_[b])) return false;
        placeGroups(a);
        placeGroups(b);
        for (int ga = gfirst_[a]; ga < gfirst_[a] + gcount_[a]; ++ga) {
            const Group &A = groups_[ga];
            if (!spheresTouch(gworld_[ga], A.radius, cb, bound_r_[b])) continue;
            for (int gb = gfirst_[b]; gb < gfirst_[b] + gcount_[b]; ++gb) {
                const Group &B = groups_[gb];
                if (!spheresTouch(gworld_[ga], A.radius, gworld_[gb], B.radius)) continue;
                placeSpheres(a, ga);
                placeSpheres(b, gb);
                for (int i = A.first; i < A.first + A.count; ++i)
                    for (int j = B.first; j < B.first + B.count; ++j)
                        if (spheresTouch(world_[i], radius_[i], world_[j], radius_[j])) return true;
            }
        }
        return false;
    }

    static void bound(const std::vector<Vec3> &c, const std::vector<double> &r, int first, int count, Vec3 &center,
                      double &radius) {
        center = Vec3::Zero();
        for (int k = first; k < first + count; ++k) center += c[k];
        center /= count;
        radius = 0;
        for (int k = first; k < first + count; ++k) radius = std::max(radius, (c[k] - center).norm() + r[k]);
        radius = radius * (1 + 1e-12) + kSlack;
    }

    // Per link: its spheres sorted along their main direction and cut into groups of at most
    // kGroupSize neighbours, each with a bounding sphere; and one bound of the whole link.
    void buildGroups() {
        const std::size_t L = links_.size();
        local_.resize(spheres_.size());
        radius_.resize(spheres_.size());
        world_.resize(spheres_.size());
        gfirst_.assign(L, 0);
        gcount_.assign(L, 0);
        bound_c_.assign(L, Vec3::Zero());
        bound_r_.assign(L, -1.0);
        for (std::size_t l = 0; l < L; ++l) {
            const int n = count_[l];
            if (n == 0) continue;
            std::vector<int> idx(n);
            Vec3 mean = Vec3::Zero();
            for (int k = 0; k < n; ++k) idx[k] = first_[l] + k, mean += spheres_[first_[l] + k].center;
            mean /= n;
            Mat3 cov = Mat3::Zero();
            for (int k : idx) cov += (spheres_[k].center - mean) * (spheres_[k].center - mean).transpose();
            const Vec3 dir = Eigen::SelfAdjointEigenSolver<Mat3>(cov).eigenvectors().col(2);
            std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) {
                return (spheres_[a].center - mean).dot(dir) < (spheres_[b].center - mean).dot(dir);
            });
            for (int k = 0; k < n; ++k) {
                local_[first_[l] + k] = spheres_[idx[k]].center;
                radius_[first_[l] + k] = spheres_[idx[k]].radius;
            }
            bound(local_, radius_, first_[l], n, bound_c_[l], bound_r_[l]);
            const int ngroups = (n + kGroupSize - 1) / kGroupSize;
            gfirst_[l] = static_cast<int>(groups_.size());
            gcount_[l] = ngroups;
            for (int g = 0; g < ngroups; ++g) {
                // Even split: 11 spheres -> 4, 4, 3 rather than 4, 4, 3 by luck or 4, 4, 2, 1.
                const int a = first_[l] + g * n / ngroups, b = first_[l] + (g + 1) * n / ngroups;
                Group G{a, b - a, Vec3::Zero(), 0.0};
                bound(local_, radius_, a, b - a, G.center, G.radius);
                groups_.push_back(G);
            }
        }
        gworld_.resize(groups_.size());
        gstamp_.assign(groups_.size(), 0);
        bound_w_.resize(L);
        for (std::size_t l = 0; l < L; ++l)
            if (count_[l] > 0) sphere_links_.push_back(static_cast<int>(l));
    }

    void rebuildObstacles() {
        obstacles_.clear();
        for (const auto &b : balls_) {
            Obstacle o{Obstacle::BALL};
            o.center = b.center;
            o.radius = b.radius;
            o.lo = b.center.array() - b.radius;
            o.hi = b.center.array() + b.radius;
            o.volume = 4.0 / 3.0 * M_PI * b.radius * b.radius * b.radius;
            obstacles_.push_back(o);
        }
        for (const auto &b : boxes_) {
            Obstacle o{Obstacle::BOX};
            o.inv = b.inv;
            o.half = b.half;
            const Vec3 ext = b.pose.linear().cwiseAbs() * b.half;
            o.lo = b.pose.translation() - ext;
            o.hi = b.pose.translation() + ext;
            o.volume = 8.0 * b.half.prod();
            obstacles_.push_back(o);
        }
        for (const auto &c : cylinders_) {
            Obstacle o{Obstacle::CYLINDER};
            o.inv = c.inv;
            o.radius = c.radius;
            o.half_length = c.half_length;
            const Vec3 axis = c.pose.linear().col(2);
            Vec3 ext;
            for (int k = 0; k < 3; ++k)
                ext[k] = std::abs(axis[k]) * c.half_length + c.radius * std::sqrt(std::max(0.0, 1 - axis[k] * axis[k]));
            o.lo = c.pose.translation() - ext;
            o.hi = c.pose.translation() + ext;
            o.volume = 2.0 * M_PI * c.radius * c.radius * c.half_length;
            obstacles_.push_back(o);
        }
        // Slack on the AABBs: the exact shape test decides, the box only rejects clear misses.
        for (auto &o : obstacles_) o.lo.array() -= kSlack, o.hi.array() += kSlack;
        std::stable_sort(obstacles_.begin(), obstacles_.end(),
                         [](const Obstacle &a, const Obstacle &b) { return a.volume > b.volume; });
    }

    std::vector<Link> links_;
    std::vector<Sphere> spheres_;
    int dof_;
    Iso base_;
    std::vector<double> lower_, upper_;
    std::vector<Box> boxes_;
    std::vector<Cylinder> cylinders_;
    std::vector<Ball> balls_;
    std::vector<Obstacle> obstacles_;
    std::vector<std::pair<int, int>> self_pairs_;
    double padding_ = 0.0;
    int c_link_ = -1;
    Iso c_offset_ = Iso::Identity();
    Vec3 c_axis_ = Vec3::UnitZ(), c_dir_ = Vec3::UnitZ();
    double c_cos_ = 1.0;
    std::vector<int> first_, count_;
    std::vector<bool> moving_;
    std::vector<int> env_links_, sphere_links_;
    // Broad-phase data: spheres in group order (local_, radius_), groups, link bounds.
    std::vector<Vec3> local_;
    std::vector<double> radius_;
    std::vector<Group> groups_;
    std::vector<int> gfirst_, gcount_;
    std::vector<Vec3> bound_c_;
    std::vector<double> bound_r_;
    // Scratch buffers: planning is single-threaded per checker.
    mutable std::vector<Iso> frames_;
    mutable std::vector<Vec3> world_, gworld_, bound_w_;
    mutable std::vector<unsigned long long> stamp_, gstamp_;
    mutable unsigned long long epoch_ = 0;
    // Counted like the scratch buffers are used: one planning thread per checker.
    mutable unsigned long long checks_ = 0;
};

}  // namespace gt
