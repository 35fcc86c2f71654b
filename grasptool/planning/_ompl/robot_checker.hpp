// Robot-as-spheres validity checking: forward kinematics of a URDF-style kinematic tree,
// sphere-vs-primitive obstacle tests, self-collision between listed link pairs and an
// optional tool orientation constraint. Kept free of OMPL so it can be tested on its own.
#pragma once

#include <Eigen/Geometry>

#include <atomic>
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

class RobotChecker {
public:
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
        world_.resize(spheres_.size());
        frames_.resize(links_.size());
        // Per-link bounding spheres for an early out (the link's spheres must be contiguous).
        const std::size_t L = links_.size();
        first_.assign(L, 0);
        count_.assign(L, 0);
        bound_c_.assign(L, Vec3::Zero());
        bound_r_.assign(L, -1.0);
        for (std::size_t i = 0; i < spheres_.size(); ++i) {
            const int l = spheres_[i].link;
            if (count_[l] == 0) first_[l] = static_cast<int>(i);
            else if (first_[l] + count_[l] != static_cast<int>(i))
                throw std::invalid_argument("the spheres of a link must be listed together");
            ++count_[l];
        }
        for (std::size_t l = 0; l < L; ++l) {
            if (count_[l] == 0) continue;
            Vec3 c = Vec3::Zero();
            for (int k = 0; k < count_[l]; ++k) c += spheres_[first_[l] + k].center;
            c /= count_[l];
            double r = 0;
            for (int k = 0; k < count_[l]; ++k)
                r = std::max(r, (spheres_[first_[l] + k].center - c).norm() + spheres_[first_[l] + k].radius);
            bound_c_[l] = c;
            bound_r_[l] = r;
        }
        bound_w_.resize(L);
        // Links that never move (the base and what is fixed to it) are not tested against the
        // scene: the robot stands on it.
        moving_.assign(L, false);
        for (std::size_t l = 0; l < L; ++l)
            moving_[l] = links_[l].q_index >= 0 || (links_[l].parent >= 0 && moving_[links_[l].parent]);
    }

    int dof() const { return dof_; }
    std::size_t numLinks() const { return links_.size(); }
    std::size_t numSpheres() const { return spheres_.size(); }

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
    }
    void setCylinders(std::vector<Cylinder> c) {
        for (auto &x : c) x.inv = x.pose.inverse(Eigen::Isometry);
        cylinders_ = std::move(c);
    }
    void setBalls(std::vector<Ball> b) { balls_ = std::move(b); }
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
            Iso t = (l.parent < 0 ? base_ : frames[l.parent]) * l.origin;
            if (l.q_index >= 0) {
                const double v = q[l.q_index];
                if (l.prismatic)
                    t.translate(l.axis * v);
                else
                    t.rotate(Eigen::AngleAxisd(v, l.axis));
            }
            frames[i] = t;
        }
    }

    bool withinLimits(const double *q) const {
        for (int i = 0; i < dof_; ++i)
            if (q[i] < lower_[i] || q[i] > upper_[i]) return false;
        return true;
    }

    // Bit flags of isValid's verdict (0 = valid).
    enum Reason { OK = 0, LIMITS = 1, ENVIRONMENT = 2, SELF = 4, CONSTRAINT = 8 };

    int classify(const double *q) const {
        ++checks_;
        if (!withinLimits(q)) return LIMITS;
        forward(q, frames_);
        if (c_link_ >= 0) {
            const Vec3 a = (frames_[c_link_] * c_offset_).linear() * c_axis_;
            if (a.dot(c_dir_) < c_cos_) return CONSTRAINT;
        }
        for (std::size_t l = 0; l < links_.size(); ++l) {
            if (count_[l] == 0) continue;
            bound_w_[l] = frames_[l] * bound_c_[l];
            const bool near = moving_[l] && hitsEnvironment(bound_w_[l], bound_r_[l] + padding_);
            for (int k = first_[l]; k < first_[l] + count_[l]; ++k) {
                world_[k] = frames_[l] * spheres_[k].center;
                if (near && hitsEnvironment(world_[k], spheres_[k].radius + padding_)) return ENVIRONMENT;
            }
        }
        for (const auto &p : self_pairs_) {
            const double rb = bound_r_[p.first] + bound_r_[p.second];
            if ((bound_w_[p.first] - bound_w_[p.second]).squaredNorm() >= rb * rb) continue;
            const Vec3 &bc = bound_w_[p.second];
            const double br = bound_r_[p.second];
            for (int i = first_[p.first]; i < first_[p.first] + count_[p.first]; ++i) {
                const double ri = spheres_[i].radius + br;
                if ((world_[i] - bc).squaredNorm() >= ri * ri) continue;  // sphere misses link B entirely
                for (int j = first_[p.second]; j < first_[p.second] + count_[p.second]; ++j) {
                    const double r = spheres_[i].radius + spheres_[j].radius;
                    if ((world_[i] - world_[j]).squaredNorm() < r * r) return SELF;
                }
            }
        }
        return OK;
    }

    bool isValid(const double *q) const { return classify(q) == OK; }

    const std::vector<Sphere> &spheres() const { return spheres_; }
    unsigned long long checks() const { return checks_.load(); }
    void resetChecks() { checks_ = 0; }

private:
    bool hitsEnvironment(const Vec3 &c, double r) const {
        for (const auto &b : balls_) {
            const double rr = r + b.radius;
            if ((c - b.center).squaredNorm() < rr * rr) return true;
        }
        for (const auto &b : boxes_) {
            const Vec3 p = b.inv * c;
            const Vec3 d = (p.cwiseAbs() - b.half).cwiseMax(0.0);
            if (d.squaredNorm() < r * r) return true;
        }
        for (const auto &cy : cylinders_) {
            const Vec3 p = cy.inv * c;
            const double radial = std::max(0.0, std::hypot(p.x(), p.y()) - cy.radius);
            const double axial = std::max(0.0, std::abs(p.z()) - cy.half_length);
            if (radial * radial + axial * axial < r * r) return true;
        }
        return false;
    }

    std::vector<Link> links_;
    std::vector<Sphere> spheres_;
    int dof_;
    Iso base_;
    std::vector<double> lower_, upper_;
    std::vector<Box> boxes_;
    std::vector<Cylinder> cylinders_;
    std::vector<Ball> balls_;
    std::vector<std::pair<int, int>> self_pairs_;
    double padding_ = 0.0;
    int c_link_ = -1;
    Iso c_offset_ = Iso::Identity();
    Vec3 c_axis_ = Vec3::UnitZ(), c_dir_ = Vec3::UnitZ();
    double c_cos_ = 1.0;
    std::vector<int> first_, count_;
    std::vector<bool> moving_;
    std::vector<Vec3> bound_c_;
    std::vector<double> bound_r_;
    // Scratch buffers: planning is single-threaded per checker.
    mutable std::vector<Vec3> bound_w_;
    mutable std::vector<Iso> frames_;
    mutable std::vector<Vec3> world_;
    mutable std::atomic<unsigned long long> checks_{0};
};

}  // namespace gt
