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
        pairShared();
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

    // Whether every interior state of the grid a + (k / n)(b - a), 0 < k < n, is valid: the same
    // verdict as isValid on each of them, with most states certified instead of checked. For a
    // stretch of the grid around its middle state, a link's spheres, groups and bound there, each
    // radius grown by how far its centre can move within the stretch (reach bounds below), cover
    // the link at every state of the stretch; a link whose grown hierarchy is clear of every
    // obstacle needs no check anywhere in the stretch, likewise a self pair (grown by the pair's
    // relative motion only). What is not clear is checked exactly at the middle state, and the two
    // halves are tried again with only that (bisection order: a blocked segment is usually blocked
    // near its middle, found first). Joint limits are convex, so between valid ends they are
    // tested only when an end is at a limit. Falls back to checking every state when the bound
    // does not hold (prismatic joints) or an orientation constraint is set.
    bool segmentValid(const double *a, const double *b, int n) const {
        if (n < 2) return true;
        seg_q_.resize(dof_);
        // Joint limits are convex: only a joint at a limit at one end could round past it
        bool near_limit = !withinLimits(a) || !withinLimits(b);
        for (int j = 0; j < dof_ && !near_limit; ++j)
            near_limit = std::min({a[j], b[j]}) - lower_[j] < 1e-9 || upper_[j] - std::max({a[j], b[j]}) < 1e-9;
        for (int k = 1; near_limit && k < n; ++k) {
            interpolate(a, b, static_cast<double>(k) / n, seg_q_.data());
            if (!withinLimits(seg_q_.data())) return false;
        }
        if (!certifiable_ || c_link_ >= 0) {
            for (int k = 1; k < n; ++k) {
                interpolate(a, b, static_cast<double>(k) / n, seg_q_.data());
                if (!isValid(seg_q_.data())) return false;
            }
            return true;
        }
        // how far each centre can move per unit of t along the segment: computed when first
        // needed (most links and pairs are cleared at their bound's level)
        seg_dq_.resize(dof_);
        for (int j = 0; j < dof_; ++j) seg_dq_[j] = std::abs(b[j] - a[j]);
        ++seg_epoch_;
        for (int l : sphere_links_) motion_bound_[l] = dot(&reach_bound_[l * dof_], seg_dq_.data());
        const int depth = 3 + static_cast<int>(std::log2(static_cast<double>(n)));  // bisection depth bound
        if (static_cast<int>(env_active_.size()) < depth + 1) env_active_.resize(depth + 1), pair_active_.resize(depth + 1);
        env_active_[0] = env_links_;
        pair_active_[0].resize(self_pairs_.size());
        for (std::size_t i = 0; i < self_pairs_.size(); ++i) pair_active_[0][i] = static_cast<int>(i);
        seg_a_ = a, seg_b_ = b, seg_n_ = n;
        return certify(1, n - 1, 0);
    }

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

    static void interpolate(const double *a, const double *b, double t, double *q, int dof) {
        for (int k = 0; k < dof; ++k) q[k] = a[k] + t * (b[k] - a[k]);
    }
    void interpolate(const double *a, const double *b, double t, double *q) const { interpolate(a, b, t, q, dof_); }

    // Grid states lo..hi of the current segment (segmentValid), links env_active_[depth] and pairs
    // pair_active_[depth] not yet certified there.
    bool certify(int lo, int hi, int depth) const {
        const int m = lo + (hi - lo) / 2;
        interpolate(seg_a_, seg_b_, static_cast<double>(m) / seg_n_, seg_q_.data());
        ++checks_;  // one forward kinematics: counted as a check
        forward(seg_q_.data(), frames_);
        ++epoch_;
        for (int l : sphere_links_) bound_w_[l] = frames_[l] * bound_c_[l];
        const double h = static_cast<double>(std::max(m - lo, hi - m)) / seg_n_;  // farthest t from m
        std::vector<int> &env_out = env_active_[depth + 1], &pair_out = pair_active_[depth + 1];
        env_out.clear();
        pair_out.clear();
        // grown by how far a centre can move within the stretch: clear, the link is clear at every
        // state of the stretch; else the exact test at m, and the halves are tried again
        for (int l : env_active_[depth]) {
            if (h > 0 && (linkMotion(l), !linkHitsEnvironment(l, h))) continue;
            if (linkHitsEnvironment(l)) return false;
            if (h > 0) env_out.push_back(l);
        }
        for (int i : pair_active_[depth]) {
            const int a = self_pairs_[i].first, b = self_pairs_[i].second;
            if (h > 0 && !linksTouchGrown(i, h)) continue;
            if (linksTouch(a, b)) return false;
            if (h > 0) pair_out.push_back(i);
        }
        if (env_out.empty() && pair_out.empty()) return true;
        // the children read env_active_[depth + 1], which only deeper levels write
        if (lo < m && !certify(lo, m - 1, depth + 1)) return false;
        if (m < hi && !certify(m + 1, hi, depth + 1)) return false;
        return true;
    }

    // reach_*[x * dof + j]: an upper bound, over all configurations, on the distance from joint
    // j's axis to centre x (a link's bound, a group's, a sphere's; 0 when joint j does not move
    // it). A joint step dq moves a point by at most its distance to the axis times |dq|, so along a
    // straight joint-space motion the centre moves at most sum_j reach_xj |dq_j|. The axis of link
    // i's joint passes through frame i's origin, and the distance from there to a point p of link
    // l is at most the sum of the origin offsets along the chain between them plus |p| in l's frame.
    void reachOf(int l, double local_norm, double *out) const {
        double below = local_norm;  // frame i origin -> the centre, for i walking up from l
        for (int j = 0; j < dof_; ++j) out[j] = 0;
        for (int i = l; i >= 0; i = links_[i].parent) {
            if (links_[i].q_index >= 0) out[links_[i].q_index] += below;
            below += links_[i].origin.translation().norm();
        }
    }
    // pair_shared_[i][j]: joint j moves both links of self pair i.
    void pairShared() {
        pair_shared_.assign(self_pairs_.size(), std::vector<char>(dof_, 0));
        // the joints of common ancestors, unless the same joint value also drives a link on only
        // one of the two chains (a mimic joint)
        for (std::size_t i = 0; i < self_pairs_.size(); ++i) {
            std::vector<char> on_a(links_.size(), 0), on_b(links_.size(), 0);
            for (int k = self_pairs_[i].first; k >= 0; k = links_[k].parent) on_a[k] = 1;
            for (int k = self_pairs_[i].second; k >= 0; k = links_[k].parent) on_b[k] = 1;
            auto &shared = pair_shared_[i];
            for (std::size_t k = 0; k < links_.size(); ++k)
                if (on_a[k] && on_b[k] && links_[k].q_index >= 0) shared[links_[k].q_index] = 1;
            for (std::size_t k = 0; k < links_.size(); ++k)
                if ((on_a[k] != on_b[k]) && links_[k].q_index >= 0) shared[links_[k].q_index] = 0;
        }
        // reach rows with the shared joints zeroed, per link: bound, groups, spheres (group order)
        pair_reach_.assign(self_pairs_.size(), {});
        pair_motion_.assign(self_pairs_.size(), {});
        pair_epoch_.assign(self_pairs_.size(), 0);
        if (reach_bound_.empty()) return;  // built before the reach bounds (constructor): redone there
        for (std::size_t i = 0; i < self_pairs_.size(); ++i) {
            auto &out = pair_reach_[i];
            auto row = [&](const double *reach) {
                for (int j = 0; j < dof_; ++j) out.push_back(pair_shared_[i][j] ? 0.0 : reach[j]);
            };
            for (int l : {self_pairs_[i].first, self_pairs_[i].second}) {
                row(&reach_bound_[l * dof_]);
                for (int g = gfirst_[l]; g < gfirst_[l] + gcount_[l]; ++g) row(&reach_group_[g * dof_]);
                for (int k = first_[l]; k < first_[l] + count_[l]; ++k) row(&reach_sphere_[k * dof_]);
            }
        }
    }
    void buildReach() {
        certifiable_ = true;
        for (const auto &l : links_)
            if (l.prismatic && l.q_index >= 0) certifiable_ = false;  // the chain lengths change
        reach_bound_.assign(links_.size() * dof_, 0.0);
        reach_group_.assign(groups_.size() * dof_, 0.0);
        reach_sphere_.assign(local_.size() * dof_, 0.0);
        for (int l : sphere_links_) {
            reachOf(l, bound_c_[l].norm(), &reach_bound_[l * dof_]);
            for (int g = gfirst_[l]; g < gfirst_[l] + gcount_[l]; ++g) {
                reachOf(l, groups_[g].center.norm(), &reach_group_[g * dof_]);
                for (int k = groups_[g].first; k < groups_[g].first + groups_[g].count; ++k)
                    reachOf(l, local_[k].norm(), &reach_sphere_[k * dof_]);
            }
        }
        pairShared();
        link_epoch_.assign(links_.size(), 0);
        motion_bound_.assign(links_.size(), 0.0);
        motion_group_.assign(groups_.size(), 0.0);
        motion_sphere_.assign(local_.size(), 0.0);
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

    // `grow` (segmentValid) adds to every radius of link l's hierarchy: false then means the
    // link is clear at every state where no centre has moved further than `grow`.
    // A grown test (segmentValid, h > 0) adds to each radius of link l's hierarchy how far its
    // centre can move within h of the segment's t (motion_*): false then means the link is clear
    // at every state of that stretch. h = 0 is the plain test.
    bool linkHitsEnvironment(int l, double h = 0) const {
        const Vec3 &bc = bound_w_[l];
        const double br = bound_r_[l] + padding_ + grow(motion_bound_[l], h);
        for (const auto &o : obstacles_) {
            if (!sphereHits(o, bc, br)) continue;
            placeGroups(l);
            for (int g = gfirst_[l]; g < gfirst_[l] + gcount_[l]; ++g) {
                const Group &G = groups_[g];
                if (G.count > 1 && !sphereHits(o, gworld_[g], G.radius + padding_ + grow(motion_group_[g], h))) continue;
                placeSpheres(l, g);
                for (int k = G.first; k < G.first + G.count; ++k)
                    if (sphereHits(o, world_[k], radius_[k] + padding_ + grow(motion_sphere_[k], h))) return true;
            }
        }
        return false;
    }

    bool linksTouch(int a, int b, double h = 0) const {
        const Vec3 &ca = bound_w_[a], &cb = bound_w_[b];
        const double rb = bound_r_[b] + grow(motion_bound_[b], h);
        if (!spheresTouch(ca, bound_r_[a] + grow(motion_bound_[a], h), cb, rb)) return false;
        placeGroups(a);
        placeGroups(b);
        for (int ga = gfirst_[a]; ga < gfirst_[a] + gcount_[a]; ++ga) {
            const Group &A = groups_[ga];
            const double ra = A.radius + grow(motion_group_[ga], h);
            if (!spheresTouch(gworld_[ga], ra, cb, rb)) continue;
            for (int gb = gfirst_[b]; gb < gfirst_[b] + gcount_[b]; ++gb) {
                const Group &B = groups_[gb];
                if (!spheresTouch(gworld_[ga], ra, gworld_[gb], B.radius + grow(motion_group_[gb], h))) continue;
                placeSpheres(a, ga);
                placeSpheres(b, gb);
                for (int i = A.first; i < A.first + A.count; ++i)
                    for (int j = B.first; j < B.first + B.count; ++j)
                        if (spheresTouch(world_[i], radius_[i] + grow(motion_sphere_[i], h), world_[j],
                                         radius_[j] + grow(motion_sphere_[j], h)))
                            return true;
            }
        }
        return false;
    }

    // linksTouch grown for pair i's relative motion (pair_motion_[i], see segmentValid).
    bool linksTouchGrown(int i, double h) const {
        const int a = self_pairs_[i].first, b = self_pairs_[i].second;
        const double *ma = pairMotion(i), *mb = ma + 1 + gcount_[a] + count_[a];
        // layout per link: bound, its groups, its spheres (in group order)
        const Vec3 &ca = bound_w_[a], &cb = bound_w_[b];
        const double rb = bound_r_[b] + grow(mb[0], h);
        if (!spheresTouch(ca, bound_r_[a] + grow(ma[0], h), cb, rb)) return false;
        placeGroups(a);
        placeGroups(b);
        const int sa = 1 + gcount_[a] - first_[a], sb = 1 + gcount_[b] - first_[b];
        for (int ga = gfirst_[a]; ga < gfirst_[a] + gcount_[a]; ++ga) {
            const Group &A = groups_[ga];
            const double ra = A.radius + grow(ma[1 + ga - gfirst_[a]], h);
            if (!spheresTouch(gworld_[ga], ra, cb, rb)) continue;
            for (int gb = gfirst_[b]; gb < gfirst_[b] + gcount_[b]; ++gb) {
                const Group &B = groups_[gb];
                if (!spheresTouch(gworld_[ga], ra, gworld_[gb], B.radius + grow(mb[1 + gb - gfirst_[b]], h))) continue;
                placeSpheres(a, ga);
                placeSpheres(b, gb);
                for (int x = A.first; x < A.first + A.count; ++x)
                    for (int y = B.first; y < B.first + B.count; ++y)
                        if (spheresTouch(world_[x], radius_[x] + grow(ma[sa + x], h), world_[y],
                                         radius_[y] + grow(mb[sb + y], h)))
                            return true;
            }
        }
        return false;
    }

    double dot(const double *x, const double *y) const {
        double m = 0;
        for (int j = 0; j < dof_; ++j) m += x[j] * y[j];
        return m;
    }
    // The motion per unit t of link l's group and sphere centres on the current segment.
    void linkMotion(int l) const {
        if (link_epoch_[l] == seg_epoch_) return;
        link_epoch_[l] = seg_epoch_;
        for (int g = gfirst_[l]; g < gfirst_[l] + gcount_[l]; ++g) motion_group_[g] = dot(&reach_group_[g * dof_], seg_dq_.data());
        for (int k = first_[l]; k < first_[l] + count_[l]; ++k) motion_sphere_[k] = dot(&reach_sphere_[k * dof_], seg_dq_.data());
    }
    // A self pair's distance changes only with the joints that do not move both links (the others
    // move the pair rigidly): pair i's centres, in pair_reach_[i]'s layout, grown by that motion.
    const double *pairMotion(int i) const {
        auto &out = pair_motion_[i];
        if (pair_epoch_[i] == seg_epoch_) return out.data();
        pair_epoch_[i] = seg_epoch_;
        const std::vector<double> &reach = pair_reach_[i];
        out.resize(reach.size() / dof_);
        for (std::size_t x = 0; x < out.size(); ++x) out[x] = dot(&reach[x * dof_], seg_dq_.data());
        return out.data();
    }

    // How far a centre moving motion per unit t can get within h of t (0 for the plain test).
    static double grow(double motion, double h) { return h > 0 ? motion * h + kSlack : 0.0; }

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
        buildReach();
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
    // Segment certification (segmentValid): reach bounds, and per call the motion per unit t of
    // each link's bound, the segment, and the links / pairs still to check at each depth.
    std::vector<double> reach_bound_, reach_group_, reach_sphere_;
    std::vector<std::vector<char>> pair_shared_;
    std::vector<std::vector<double>> pair_reach_;  // per pair: reach rows of a's then b's centres
    mutable std::vector<std::vector<double>> pair_motion_;
    mutable unsigned long long seg_epoch_ = 0;
    mutable std::vector<unsigned long long> link_epoch_, pair_epoch_;
    bool certifiable_ = true;
    mutable std::vector<double> motion_bound_, motion_group_, motion_sphere_, seg_q_, seg_dq_;
    mutable const double *seg_a_ = nullptr, *seg_b_ = nullptr;
    mutable int seg_n_ = 0;
    mutable std::vector<std::vector<int>> env_active_, pair_active_;
    // Scratch buffers: planning is single-threaded per checker.
    mutable std::vector<Iso> frames_;
    mutable std::vector<Vec3> world_, gworld_, bound_w_;
    mutable std::vector<unsigned long long> stamp_, gstamp_;
    mutable unsigned long long epoch_ = 0;
    // Counted like the scratch buffers are used: one planning thread per checker.
    mutable unsigned long long checks_ = 0;
};

}  // namespace gt
