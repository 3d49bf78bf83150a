// Which motions keep the robot clear of a scene and of itself (mmagents/scene/collisions.py's
// World): its motion check (reach) and its clearance, over the World's own
// pinocchio::GeometryModel and the arrays its checks run on (World.tables()), measured by
// coal through Pinocchio on this World's own GeometryData. One function per Python twin,
// the same operations in the same order; each distance query starts from the same guess as
// the Python's, so the same placements give the same distance.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <numeric>
#include <type_traits>
#include <vector>

#include <pinocchio/algorithm/geometry.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/collision/distance.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/geometry.hpp>
#include <pinocchio/multibody/model.hpp>

#include "motions.hpp"

namespace mmagents {

// collisions.REACHES_KEPT and STARTS_KEPT: how many motions' answers and states' facts kept.
constexpr size_t REACHES_KEPT = 32;
constexpr size_t STARTS_KEPT = 4;

// A scene's obstacle as Obstacle.distances reads it (kind 0 box, 1 sphere, 2 cylinder).
struct Obstacle {
  int kind = 0;
  double dimensions[3] = {0.0, 0.0, 0.0};  // a box's size, a sphere's radius, a cylinder's
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world_R_obstacle
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // its centre in the world [m]
};

// World.tables(): the arrays a World's checks run on (its _index), as the Python built them.
struct Tables {
  int bodies = 0;  // the first so many geometry objects are the robot's
  std::vector<double> required;  // each pair's limit [m]
  std::vector<int> scene_pairs;  // the pairs of a body and an obstacle
  std::vector<Eigen::Vector3d> centres;  // each object's bounding sphere centre, own frame
  std::vector<double> radii;  // and its radius [m]
  std::vector<Eigen::Vector3d> fixed;  // the obstacles' centres in the world [m]
  std::vector<int> firsts, seconds;  // each pair's objects
  std::vector<double> reaches;  // each pair's two radii summed
  std::vector<double> scene_radii;  // each scene pair's body radius plus the margin
  std::vector<int> joint_of;  // the joint of each tangent coordinate
  std::vector<double> weights;  // motions.weights
  std::vector<Obstacle> obstacles;  // the scene's, in its order
};

// Obstacle.distances: how far each point (world frame [m]) is from the obstacle; negative
// inside (a lower bound's ingredient only: the checks measure every pair that matters).
inline double obstacle_distance(const Obstacle& o, const Eigen::Vector3d& point) {
  const Eigen::Vector3d d = point - o.translation;
  double local[3];
  for (int j = 0; j < 3; ++j)
    local[j] = (d[0] * o.rotation(0, j) + d[1] * o.rotation(1, j)) + d[2] * o.rotation(2, j);
  if (o.kind == 1)
    return std::sqrt((local[0] * local[0] + local[1] * local[1]) + local[2] * local[2]) -
           o.dimensions[0];
  double excess[3];
  int n = 3;
  if (o.kind == 0) {
    for (int j = 0; j < 3; ++j) excess[j] = std::fabs(local[j]) - 0.5 * o.dimensions[j];
  } else {
    excess[0] = std::sqrt(local[0] * local[0] + local[1] * local[1]) - o.dimensions[0];
    excess[1] = std::fabs(local[2]) - 0.5 * o.dimensions[1];
    n = 2;
  }
  double squares = 0.0, largest = excess[0];
  for (int j = 0; j < n; ++j) {
    const double e = std::fmax(excess[j], 0.0);
    squares += e * e;
    largest = std::fmax(largest, excess[j]);
  }
  return std::sqrt(squares) + std::fmin(largest, 0.0);
}

class World {
 public:
  World(const pinocchio::Model& model, const pinocchio::GeometryModel& geometry, Tables tables)
      : model_(model),
        geometry_(geometry),
        tables_(std::move(tables)),
        model_data_(model),
        data_(geometry) {
    for (coal::DistanceRequest& request : data_.distanceRequests)
      request.gjk_initial_guess = coal::GJKInitialGuess::CachedGuess;
    joint_of_q_.assign(static_cast<size_t>(model.nq), 0);
    for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
      for (int c = 0; c < model.nqs[j]; ++c) joint_of_q_[model.idx_qs[j] + c] = static_cast<int>(j);
    for (size_t k = 0; k < tables_.firsts.size(); ++k) {  // obstacles hang from joint 0
      first_joints_.push_back(geometry.geometryObjects[tables_.firsts[k]].parentJoint);
      second_joints_.push_back(geometry.geometryObjects[tables_.seconds[k]].parentJoint);
    }
    scene_index_.assign(tables_.firsts.size(), -1);
    for (size_t s = 0; s < tables_.scene_pairs.size(); ++s)
      scene_index_[tables_.scene_pairs[s]] = static_cast<int>(s);
  }

  // World.clearance: the least distance between a robot body and the scene at q [m] (inf
  // for an empty scene).
  double clearance(const Eigen::VectorXd& q) {
    if (tables_.scene_pairs.empty()) return std::numeric_limits<double>::infinity();
    Start& at = start(q);
    const int index = least(at, tables_.scene_pairs);
    return at.slack[index] + tables_.required[index];
  }

  // World.admits_motion: whether the motion from q_from (admitted) to q_to keeps the margin.
  bool admits_motion(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to) {
    return reach(q_from, q_to) >= 1.0;
  }

  // World.reach: how far along the motion the margin holds (the last few answers kept).
  double reach(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to) {
    for (const Reached& known : reached_)
      if (same(known.from, q_from) && same(known.to, q_to)) return known.reach;
    const double found = unkept_reach(q_from, q_to);
    reached_.push_back({q_from, q_to, found});
    if (reached_.size() > REACHES_KEPT) reached_.pop_front();
    return found;
  }

 private:
  struct Reached {
    Eigen::VectorXd from, to;
    double reach;
  };

  // q.tobytes() == other.tobytes()
  static bool same(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return a.size() == b.size() &&
           std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
  }

  // World._start: the facts of q every motion from it needs (computed once, a few kept);
  // each pair's slack starts as its bounding spheres' (a lower bound).
  Start& start(const Eigen::VectorXd& q) {
    for (Start& known : starts_)
      if (same(known.q, q)) return known;
    pinocchio::computeJointJacobians(model_, model_data_, q);
    pinocchio::updateGeometryPlacements(model_, model_data_, geometry_, data_);
    Start made;
    made.q = q;
    for (int i = 0; i < static_cast<int>(tables_.centres.size()); ++i)
      made.centres.push_back(placed_centre(i));
    made.slack = bounds(made.centres);
    made.exact.assign(made.slack.size(), 0);
    made.jacobian = model_data_.J;
    if (!starts_.empty()) inherit(made, starts_.back());
    starts_.push_back(std::move(made));
    if (starts_.size() > STARTS_KEPT) starts_.pop_front();
    return starts_.back();
  }

  // World._inherit: take from `last` the measured slack of the pairs placed as they were
  // there (both bodies' joints below no coordinate that differs, to the bit).
  void inherit(Start& made, const Start& last) const {
    std::vector<char> moved(model_.njoints, 0);
    for (Eigen::Index i = 0; i < made.q.size(); ++i)
      if (std::memcmp(&made.q[i], &last.q[i], sizeof(double)) != 0)
        for (pinocchio::JointIndex k : model_.subtrees[joint_of_q_[i]]) moved[k] = 1;
    for (size_t k = 0; k < made.slack.size(); ++k) {
      if (!last.exact[k] || moved[first_joints_[k]] || moved[second_joints_[k]]) continue;
      made.slack[k] = last.slack[k];
      made.exact[k] = 1;
    }
  }

  // World._bounds: each pair's slack bounded below by the bounding spheres at `centres`.
  std::vector<double> bounds(const std::vector<Eigen::Vector3d>& centres) const {
    std::vector<double> slack(tables_.firsts.size());
    for (size_t k = 0; k < slack.size(); ++k)
      slack[k] =
          bound(static_cast<int>(k), centres[tables_.firsts[k]], centres[tables_.seconds[k]]);
    return slack;
  }

  // World._bounds of pair k, its objects' sphere centres `first` and `second` [m]: the
  // spheres' gap less the limit; for a scene pair, from the body's sphere to the obstacle.
  double bound(int k, const Eigen::Vector3d& first, const Eigen::Vector3d& second) const {
    const int s = scene_index_[k];
    if (s >= 0)
      return obstacle_distance(tables_.obstacles[tables_.seconds[k] - tables_.bodies], first) -
             tables_.scene_radii[s];
    const Eigen::Vector3d d = first - second;
    const double apart = std::sqrt((d[0] * d[0] + d[2] * d[2]) + d[1] * d[1]);
    return (apart - tables_.reaches[k]) - tables_.required[k];
  }

  // updateGeometryPlacements for pair k's two objects alone (what the Python's placing of
  // every object gives them): from model_data_'s joint placements, an obstacle's its own.
  void place_pair(int k) {
    for (const pinocchio::GeomIndex i : {geometry_.collisionPairs[k].first,
                                         geometry_.collisionPairs[k].second}) {
      const pinocchio::GeometryObject& object = geometry_.geometryObjects[i];
      if (object.parentJoint > 0)
        data_.oMg[i] = model_data_.oMi[object.parentJoint] * object.placement;
      else
        data_.oMg[i] = object.placement;
    }
  }

  // World._placed_centres of object i: its bounding sphere's centre at data_'s placements.
  Eigen::Vector3d placed_centre(int i) const {
    if (i >= tables_.bodies) return tables_.fixed[i - tables_.bodies];
    return data_.oMg[i].act(tables_.centres[i]);
  }

  // World._distance: pair `index`'s distance at the placements in data_ [m], each query
  // started from the same guess (coal's default direction, no support hint).
  double distance(int index) {
    coal::DistanceRequest& request = data_.distanceRequests[index];
    request.cached_gjk_guess = coal::Vec3s(1.0, 0.0, 0.0);
    request.cached_support_func_guess = coal::support_func_guess_t::Zero();
    return pinocchio::computeDistance(geometry_, data_, static_cast<pinocchio::PairIndex>(index))
        .min_distance;
  }

  // World._measure: these pairs' slack at the start measured exactly (those not yet).
  void measure(Start& at, const std::vector<int>& pairs) {
    std::vector<int> left;
    for (int index : pairs)
      if (!at.exact[index]) left.push_back(index);
    if (left.empty()) return;
    pinocchio::forwardKinematics(model_, model_data_, at.q);
    for (int index : left) place_pair(index);
    for (int index : left) {
      at.slack[index] = distance(index) - tables_.required[index];
      at.exact[index] = 1;
    }
  }

  // World._least: the pair of `among` of least slack at the start, measured exactly (in the
  // order of their bounds, until the next bound is no less than the least measured).
  int least(Start& at, const std::vector<int>& among) {
    double lowest = std::numeric_limits<double>::infinity();
    for (int index : among)
      if (at.exact[index]) lowest = py_min(lowest, at.slack[index]);
    std::vector<int> order(among);
    std::stable_sort(order.begin(), order.end(),
                     [&at](int a, int b) { return at.slack[a] < at.slack[b]; });
    for (int index : order) {
      if (at.slack[index] >= lowest) break;
      if (!at.exact[index]) measure(at, {index});
      lowest = py_min(lowest, at.slack[index]);
    }
    int found = among[0];
    for (int index : among)
      if (at.slack[index] < at.slack[found]) found = index;
    return found;
  }

  // World._reach: how far the margin holds along the motion (1.0 all the way), the pairs it
  // can bring closer followed by conservative advancement from the start's distances.
  double unkept_reach(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to) {
    Eigen::VectorXd delta(model_.nv);
    pinocchio::difference(model_, q_from, q_to, delta);
    std::vector<int> moving;
    for (Eigen::Index i = 0; i < delta.size(); ++i)
      if (delta[i] != 0.0 || std::isnan(delta[i])) moving.push_back(tables_.joint_of[i]);
    if (moving.empty()) return 1.0;
    std::sort(moving.begin(), moving.end());
    moving.erase(std::unique(moving.begin(), moving.end()), moving.end());
    const Motion& along = motion(moving);
    if (along.pairs.empty()) return 1.0;
    Start& at = start(q_from);
    std::vector<double> speeds;
    rates(at, delta, along, tables_.weights, speeds);
    std::vector<int> pairs;
    std::vector<double> pending_speeds, slack;
    for (size_t k = 0; k < along.pairs.size(); ++k) {
      if (!(at.slack[along.pairs[k]] < speeds[k])) continue;  // proven by the spheres
      pairs.push_back(along.pairs[k]);
      pending_speeds.push_back(speeds[k]);
    }
    if (pairs.empty()) return 1.0;
    measure(at, pairs);
    for (int index : pairs) slack.push_back(at.slack[index]);
    Eigen::VectorXd q(model_.nq), step(model_.nv);
    auto slack_at = [&](double t, const std::vector<int>& which, std::vector<double>& found,
                        auto carried) {  // motions.SlackAt (carried: nullptr, or a Carried)
      if (t < 1.0) {
        step = delta * t;
        pinocchio::integrate(model_, q_from, step, q);
      } else {
        q = q_to;
      }
      pinocchio::forwardKinematics(model_, model_data_, q);
      for (int i : which) place_pair(pairs[i]);  // the rest as they were: never read here
      found.clear();
      for (int i : which) {
        const int index = pairs[i];
        if constexpr (!std::is_null_pointer_v<decltype(carried)>) {
          const double least = bound(index, placed_centre(tables_.firsts[index]),
                                     placed_centre(tables_.seconds[index]));
          if (carried(i, least)) {  // the spheres carry it past the end: no query
            found.push_back(least);
            continue;
          }
        }
        found.push_back(distance(index) - tables_.required[index]);
      }
    };
    return advance(slack_at, slack, pending_speeds);
  }

  // World._motion: the pairs a motion of `moving` can change (one body moved, the other
  // not), and their bodies.
  const Motion& motion(const std::vector<int>& moving) {
    auto cached = motions_.find(moving);
    if (cached != motions_.end()) return cached->second;
    std::vector<char> moved(model_.njoints, 0);
    for (int j : moving)
      for (pinocchio::JointIndex k : model_.subtrees[j]) moved[k] = 1;
    Motion made;
    std::vector<int> still;
    const auto& objects = geometry_.geometryObjects;
    for (size_t index = 0; index < geometry_.collisionPairs.size(); ++index) {
      const pinocchio::CollisionPair& pair = geometry_.collisionPairs[index];
      const bool first = moved[objects[pair.first].parentJoint] != 0;
      if (first == (moved[objects[pair.second].parentJoint] != 0)) continue;
      made.pairs.push_back(static_cast<int>(index));
      made.ends.push_back(static_cast<int>(first ? pair.first : pair.second));
      still.push_back(static_cast<int>(first ? pair.second : pair.first));
    }
    made.ends.insert(made.ends.end(), still.begin(), still.end());
    for (int end : made.ends) made.radii.push_back(tables_.radii[end]);
    if (moving.size() == 1) {
      made.column = model_.idx_vs[moving[0]];
      made.columns = model_.nvs[moving[0]];
    }
    return motions_.emplace(moving, std::move(made)).first->second;
  }

  const pinocchio::Model& model_;
  const pinocchio::GeometryModel& geometry_;
  Tables tables_;
  pinocchio::Data model_data_;
  pinocchio::GeometryData data_;
  std::deque<Start> starts_;
  std::deque<Reached> reached_;
  std::map<std::vector<int>, Motion> motions_;
  std::vector<int> joint_of_q_;  // the joint of each coordinate of q
  std::vector<size_t> first_joints_, second_joints_;  // each pair's objects' joints
  std::vector<int> scene_index_;  // each pair's place in scene_pairs (-1: a self pair)
};

}  // namespace mmagents
