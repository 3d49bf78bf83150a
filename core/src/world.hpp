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

#include <coal/shape/convex.h>
#include <coal/shape/geometric_shapes.h>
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
// How far coal's distance may fall short of the true one by its rounding [m] (seen: 8e-12,
// a cylinder's end flat on a box): a box bound (World::box_bound) proves only this much
// less, so that where it spares a measure the measure would have found no less.
constexpr double ROUNDING_M = 1e-6;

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
    const double e = np_maximum(excess[j], 0.0);
    squares += e * e;
    largest = np_maximum(largest, excess[j]);
  }
  return std::sqrt(squares) + np_minimum(largest, 0.0);
}

// collisions.Extent: a shape as far as how far it reaches along a direction needs (kind
// 0 a hull, 1 a box, 2 a sphere, 3 a cylinder, 4 a capsule; -1 any other: no plane).
struct Extent {
  int kind = -1;
  double sizes[3] = {0.0, 0.0, 0.0};  // half sides; a radius; a radius and half length
  const std::vector<coal::Vec3s>* points = nullptr;  // a hull's vertices, its own frame
};

// collisions._extent: what farthest() needs of a coal shape.
inline Extent extent_of(const coal::CollisionGeometry* shape) {
  Extent e;
  const auto* base = dynamic_cast<const coal::ShapeBase*>(shape);
  if (base == nullptr || base->getSweptSphereRadius() != 0.0) return e;
  if (const auto* hull = dynamic_cast<const coal::ConvexBase*>(shape)) {
    if (hull->points && !hull->points->empty()) {
      e.kind = 0;
      e.points = hull->points.get();
    }
  } else if (const auto* box = dynamic_cast<const coal::Box*>(shape)) {
    e.kind = 1;
    for (int j = 0; j < 3; ++j) e.sizes[j] = box->halfSide[j];
  } else if (const auto* sphere = dynamic_cast<const coal::Sphere*>(shape)) {
    e.kind = 2;
    e.sizes[0] = sphere->radius;
  } else if (const auto* cylinder = dynamic_cast<const coal::Cylinder*>(shape)) {
    e.kind = 3;
    e.sizes[0] = cylinder->radius;
    e.sizes[1] = cylinder->halfLength;
  } else if (const auto* capsule = dynamic_cast<const coal::Capsule*>(shape)) {
    e.kind = 4;
    e.sizes[0] = capsule->radius;
    e.sizes[1] = capsule->halfLength;
  }
  return e;
}

// collisions._farthest: how far the placed shape reaches along the unit direction u [m].
inline double farthest(const Extent& e, const pinocchio::SE3& placement, const double u[3]) {
  const Eigen::Matrix3d& r = placement.rotation();
  const Eigen::Vector3d& p = placement.translation();
  const double lx = (r(0, 0) * u[0] + r(1, 0) * u[1]) + r(2, 0) * u[2];  // R^T u
  const double ly = (r(0, 1) * u[0] + r(1, 1) * u[1]) + r(2, 1) * u[2];
  const double lz = (r(0, 2) * u[0] + r(1, 2) * u[1]) + r(2, 2) * u[2];
  const double offset = (u[0] * p[0] + u[1] * p[1]) + u[2] * p[2];
  double local;
  if (e.kind == 0) {
    const std::vector<coal::Vec3s>& points = *e.points;
    local = (lx * points[0][0] + ly * points[0][1]) + lz * points[0][2];
    for (const coal::Vec3s& x : points) {
      const double along = (lx * x[0] + ly * x[1]) + lz * x[2];
      if (along > local) local = along;
    }
  } else if (e.kind == 1) {
    local = (std::fabs(lx) * e.sizes[0] + std::fabs(ly) * e.sizes[1]) + std::fabs(lz) * e.sizes[2];
  } else if (e.kind == 2) {
    local = e.sizes[0];
  } else if (e.kind == 3) {
    local = std::fabs(lz) * e.sizes[1] + e.sizes[0] * std::sqrt(lx * lx + ly * ly);
  } else {
    local = std::fabs(lz) * e.sizes[1] + e.sizes[0];
  }
  return offset + local;
}

// The half sides of a shape's local AABB (computed by the Python World) [m]: infinite,
// so that it bounds nothing, for a shape swept by a sphere or an AABB not made.
inline Eigen::Vector3d halves_of(const coal::CollisionGeometry* shape) {
  const auto* base = dynamic_cast<const coal::ShapeBase*>(shape);
  const Eigen::Vector3d halves = 0.5 * (shape->aabb_local.max_ - shape->aabb_local.min_);
  if ((base != nullptr && base->getSweptSphereRadius() != 0.0) || !halves.allFinite() ||
      (halves.array() < 0.0).any())
    return Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  return halves;
}

class World {
 public:
  World(const pinocchio::Model& model, const pinocchio::GeometryModel& geometry, Tables tables)
      : model_(model),
        geometry_(geometry),
        tables_(std::move(tables)),
        model_data_(model),
        data_(geometry) {
    joint_of_q_.assign(static_cast<size_t>(model.nq), 0);
    for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
      for (int c = 0; c < model.nqs[j]; ++c) joint_of_q_[model.idx_qs[j] + c] = static_cast<int>(j);
    for (size_t k = 0; k < tables_.firsts.size(); ++k) {  // obstacles hang from joint 0
      first_joints_.push_back(geometry.geometryObjects[tables_.firsts[k]].parentJoint);
      second_joints_.push_back(geometry.geometryObjects[tables_.seconds[k]].parentJoint);
    }
    for (const pinocchio::GeometryObject& object : geometry.geometryObjects) {
      extents_.push_back(extent_of(object.geometry.get()));
      halves_.push_back(halves_of(object.geometry.get()));
    }
    for (size_t k = 0; k < tables_.firsts.size(); ++k)
      planed_.push_back(extents_[tables_.firsts[k]].kind >= 0 &&
                        extents_[tables_.seconds[k]].kind >= 0);
    for (size_t k = 0; k < tables_.required.size(); ++k) all_pairs_.push_back(static_cast<int>(k));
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

  // World.admits: whether q keeps the margin from the scene and is free of self-contact
  // (World.worst's pair, of every pair: its distance no less than its limit).
  bool admits(const Eigen::VectorXd& q) {
    if (all_pairs_.empty()) return true;
    Start& at = start(q);
    const int index = least(at, all_pairs_);
    const double limit = tables_.required[index];
    return at.slack[index] + limit >= limit;
  }

  // World.clearance with its pair: (the distance [m], the pair's index; -1 for an empty
  // scene, whose distance is inf).
  std::pair<double, int> clearance_of(const Eigen::VectorXd& q) {
    if (tables_.scene_pairs.empty()) return {std::numeric_limits<double>::infinity(), -1};
    Start& at = start(q);
    const int index = least(at, tables_.scene_pairs);
    return {at.slack[index] + tables_.required[index], index};
  }

  // Each pair's box bound at q (World::box_bound: what the tests compare with coal's).
  std::vector<double> box_bounds(const Eigen::VectorXd& q) {
    const Start& at = start(q);
    std::vector<double> found(tables_.firsts.size());
    for (size_t k = 0; k < found.size(); ++k) found[k] = box_bound(at, static_cast<int>(k));
    return found;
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
    pinocchio::computeJointJacobians(model_, model_data_, q);  // its placements too
    placed_ = q;
    pinocchio::updateGeometryPlacements(model_, model_data_, geometry_, data_);
    Start made;
    made.q = q;
    for (int i = 0; i < static_cast<int>(tables_.centres.size()); ++i)
      made.centres.push_back(placed_centre(i));
    made.slack = bounds(made.centres);
    made.placements.assign(data_.oMg.begin(), data_.oMg.end());
    made.boxed.assign(made.slack.size(), 0);
    const size_t pairs = made.slack.size();
    made.exact.assign(pairs, 0);
    made.jacobian = model_data_.J;
    made.normals.assign(pairs, Eigen::Vector3d::Zero());
    made.gaps.assign(pairs, std::numeric_limits<double>::quiet_NaN());
    made.guesses.assign(pairs, Eigen::Vector3d::Zero());
    made.hints.assign(pairs, Eigen::Vector2i::Zero());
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
      made.normals[k] = last.normals[k];
      made.gaps[k] = last.gaps[k];
      made.guesses[k] = last.guesses[k];
      made.hints[k] = last.hints[k];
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

  // A lower bound of pair k's slack as coal measures it (the C++ World's own: an answer
  // found with it is the one found without) from its objects' local AABBs as boxes placed
  // at a and b, their centres at ca and cb: the widest gap between the boxes along one of
  // their six axes, less the pair's limit and ROUNDING_M. The AABBs hold the shapes, so the
  // shapes are no nearer. Where the boxes overlap, -inf: coal's depth of a penetration is
  // not the least one (seen 10 mm deeper than the boxes allow), so they bound nothing.
  double box_bound(int k, const pinocchio::SE3& a, const pinocchio::SE3& b,
                   const Eigen::Vector3d& ca, const Eigen::Vector3d& cb) const {
    const Eigen::Vector3d& ha = halves_[tables_.firsts[k]];
    const Eigen::Vector3d& hb = halves_[tables_.seconds[k]];
    const Eigen::Matrix3d turn = a.rotation().transpose() * b.rotation();  // b's axes in a's
    const Eigen::Vector3d apart = cb - ca;
    const Eigen::Vector3d in_a = a.rotation().transpose() * apart;
    const Eigen::Vector3d in_b = b.rotation().transpose() * apart;
    double widest = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {  // along a's axis i (b's half width there), then b's
      const double of_b = (std::fabs(turn(i, 0)) * hb[0] + std::fabs(turn(i, 1)) * hb[1]) +
                          std::fabs(turn(i, 2)) * hb[2];
      widest = std::max(widest, (std::fabs(in_a[i]) - ha[i]) - of_b);
      const double of_a = (std::fabs(turn(0, i)) * ha[0] + std::fabs(turn(1, i)) * ha[1]) +
                          std::fabs(turn(2, i)) * ha[2];
      widest = std::max(widest, (std::fabs(in_b[i]) - hb[i]) - of_a);
    }
    if (!(widest > ROUNDING_M)) return -std::numeric_limits<double>::infinity();
    return (widest - tables_.required[k]) - ROUNDING_M;
  }

  // box_bound of pair k at the start `at`'s placements.
  double box_bound(const Start& at, int k) const {
    const int a = tables_.firsts[k], b = tables_.seconds[k];
    return box_bound(k, at.placements[a], at.placements[b], at.centres[a], at.centres[b]);
  }

  // Start `at`'s slack of pair k bounded by the boxes too (once; a measured pair's is exact).
  double boxed(Start& at, int k) const {
    if (!at.exact[k] && !at.boxed[k]) {
      at.boxed[k] = 1;
      at.slack[k] = std::max(at.slack[k], box_bound(at, k));
    }
    return at.slack[k];
  }

  // model_data_'s joint placements at q (forwardKinematics, unless they are there already:
  // computeJointJacobians places them by the same operations).
  void kinematics(const Eigen::VectorXd& q) {
    if (same(placed_, q)) return;
    pinocchio::forwardKinematics(model_, model_data_, q);
    placed_ = q;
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

  // World._query: pair `index` at the placements in data_, GJK started at `guess` (cold: a
  // state's measure, from the shapes' AABB centres) and `hint`: its distance [m], coal's
  // unit normal (first shape to second), and where GJK and its support functions ended,
  // into `guess` and `hint`.
  double query(int index, bool cold, Eigen::Vector3d& normal, Eigen::Vector3d& guess,
               Eigen::Vector2i& hint) {
    coal::DistanceRequest& request = data_.distanceRequests[index];
    request.gjk_initial_guess = coal::GJKInitialGuess::CachedGuess;
    request.cached_gjk_guess = cold ? cold_guess(index) : guess;
    request.cached_support_func_guess = hint;
    const coal::DistanceResult& result =
        pinocchio::computeDistance(geometry_, data_, static_cast<pinocchio::PairIndex>(index));
    normal = result.normal;
    guess = result.cached_gjk_guess;
    hint = result.cached_support_func_guess;
    return result.min_distance;
  }

  // World._cold_guess: where GJK starts pair `index` at data_'s placements whatever came
  // before: from the second shape's AABB centre to the first's, in the first's frame.
  Eigen::Vector3d cold_guess(int index) const {
    const pinocchio::CollisionPair& pair = geometry_.collisionPairs[index];
    const pinocchio::SE3& first = data_.oMg[pair.first];
    const Eigen::Matrix3d& r = first.rotation();
    const Eigen::Vector3d& t = first.translation();
    const Eigen::Vector3d centre = data_.oMg[pair.second].act(tables_.centres[pair.second]);
    const double d[3] = {centre[0] - t[0], centre[1] - t[1], centre[2] - t[2]};
    const Eigen::Vector3d& own = tables_.centres[pair.first];
    Eigen::Vector3d guess;
    for (int j = 0; j < 3; ++j)
      guess[j] = own[j] - ((r(0, j) * d[0] + r(1, j) * d[1]) + r(2, j) * d[2]);
    if (guess[0] == 0.0 && guess[1] == 0.0 && guess[2] == 0.0) return {1.0, 0.0, 0.0};
    return guess;
  }

  // World._gap: pair `index`'s gap across the plane of `normal` at data_ less its limit: the
  // least normal . x of its second shape less the most of its first (-inf: not both convex).
  double gap(int index, const Eigen::Vector3d& normal) const {
    if (!planed_[index]) return -std::numeric_limits<double>::infinity();
    const int first = tables_.firsts[index], second = tables_.seconds[index];
    const double along[3] = {normal[0], normal[1], normal[2]};
    const double opposite[3] = {-normal[0], -normal[1], -normal[2]};
    const double back = farthest(extents_[first], data_.oMg[first], along);
    const double ahead = -farthest(extents_[second], data_.oMg[second], opposite);
    return (ahead - back) - tables_.required[index];
  }

  // World._measure: these pairs' slack at the start measured exactly (those not yet), each
  // query started cold (from the shapes' centres, no support hint).
  void measure(Start& at, const std::vector<int>& pairs) {
    std::vector<int> left;
    for (int index : pairs)
      if (!at.exact[index]) left.push_back(index);
    if (left.empty()) return;
    kinematics(at.q);
    for (int index : left) place_pair(index);
    for (int index : left) {
      Eigen::Vector3d guess(1.0, 0.0, 0.0);  // unread: cold
      Eigen::Vector2i hint = Eigen::Vector2i::Zero();
      const double found = query(index, true, at.normals[index], guess, hint);
      at.slack[index] = found - tables_.required[index];
      at.gaps[index] = std::numeric_limits<double>::quiet_NaN();  // gaps(): where needed
      at.guesses[index] = guess;
      at.hints[index] = hint;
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
      if (!at.exact[index] && boxed(at, index) > lowest) continue;  // the boxes: farther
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
    rates(at, delta, along, tables_.weights, rates_);
    std::vector<int> pairs;
    std::vector<double> speeds, levers;
    for (size_t k = 0; k < along.pairs.size(); ++k) {
      if (!(at.slack[along.pairs[k]] < rates_.speeds[k])) continue;  // proven by the spheres
      if (!(boxed(at, along.pairs[k]) < rates_.speeds[k])) continue;  // or by the boxes
      pairs.push_back(along.pairs[k]);
      speeds.push_back(rates_.speeds[k]);
      levers.push_back(rates_.screwed ? lever(at, along, rates_, k) : 0.0);
    }
    if (pairs.empty()) return 1.0;
    measure(at, pairs);
    std::vector<Eigen::Vector3d> guesses;
    std::vector<Eigen::Vector2i> hints;
    for (int index : pairs) {
      guesses.push_back(at.guesses[index]);
      hints.push_back(at.hints[index]);
    }
    const double inf = std::numeric_limits<double>::infinity();
    auto across = [&](size_t i, const Eigen::Vector3d& normal) {  // the plane's closing speed
      if (!rates_.screwed || !planed_[pairs[i]]) return inf;
      return closing(rates_.screw, levers[i], normal);
    };
    std::vector<Found> first;
    std::vector<size_t> gapless;  // pairs whose start gap is needed and not yet found
    for (size_t i = 0; i < pairs.size(); ++i) {
      const int index = pairs[i];
      first.push_back({at.slack[index], at.gaps[index], across(i, at.normals[index])});
      if (first.back().closing < speeds[i] && std::isnan(at.gaps[index])) gapless.push_back(i);
    }
    if (!gapless.empty()) {  // World._start_gaps: at the start's placements
      kinematics(at.q);
      for (size_t i : gapless) place_pair(pairs[i]);
      for (size_t i : gapless) {
        at.gaps[pairs[i]] = gap(pairs[i], at.normals[pairs[i]]);
        first[i].gap = at.gaps[pairs[i]];
      }
    }
    Eigen::VectorXd q(model_.nq), step(model_.nv);
    Eigen::Vector3d normal;
    auto slack_at = [&](double t, const std::vector<int>& which, std::vector<Found>& found,
                        auto carried) {  // motions.SlackAt (carried: nullptr, or a Carried)
      if (t < 1.0) {
        step = delta * t;
        pinocchio::integrate(model_, q_from, step, q);
      } else {
        q = q_to;
      }
      kinematics(q);
      for (int i : which) place_pair(pairs[i]);  // the rest as they were: never read here
      found.clear();
      for (int i : which) {
        const int index = pairs[i];
        if constexpr (!std::is_null_pointer_v<decltype(carried)>) {
          const int a = tables_.firsts[index], b = tables_.seconds[index];
          const Eigen::Vector3d ca = placed_centre(a), cb = placed_centre(b);
          double least = bound(index, ca, cb);
          if (!carried(i, least)) {  // the boxes, where they prove a positive slack (at t
            // = 1 a bound of 0 or a hair below it carries a pair, and would be crossed)
            const double boxes = box_bound(index, data_.oMg[a], data_.oMg[b], ca, cb);
            if (boxes > 0.0) least = std::max(least, boxes);
          }
          if (carried(i, least)) {  // the spheres or boxes carry it past the end: no query
            found.push_back(slack_only(least));
            continue;
          }
        }
        const double distance = query(index, false, normal, guesses[i], hints[i]);
        const double closes = across(i, normal);  // used where it is the slower bound
        const double beyond = closes < speeds[i] ? gap(index, normal) : -inf;
        found.push_back({distance - tables_.required[index], beyond, closes});
      }
    };
    return advance(slack_at, first, speeds);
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
  std::vector<int> all_pairs_;    // 0 .. pairs - 1 (World._all_pairs)
  std::vector<Extent> extents_;  // each object's, for the gaps across planes
  std::vector<char> planed_;  // whether a pair's two shapes are convex (coal's normal a plane)
  Rates rates_;  // a motion's, kept for its buffers
  std::vector<Eigen::Vector3d> halves_;  // each object's local AABB's half sides [m]
  Eigen::VectorXd placed_;  // where model_data_'s joint placements are
};

}  // namespace mmagents
