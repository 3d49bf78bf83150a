// mmagents.runtimes._core: the compiled agents, bound with nanobind. The Robot's own
// Pinocchio Model and a World's own GeometryModel come in through their Boost.Python
// objects (the ones the hardened loader and World.of built: no URDF or mesh is read here);
// a whole attempt runs in one call, the GIL released.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <boost/python.hpp>
#include <boost/version.hpp>
#include <coal/config.hh>
#include <pinocchio/config.hpp>
#include <pinocchio/math.hpp>

#include <algorithm>
#include <memory>
#include <mutex>
#include <string>

#include "pool.hpp"
#include "supervisor.hpp"

namespace nb = nanobind;
using namespace mmagents;

namespace {

// The C++ object inside a Pinocchio Python object (Boost.Python's registry resolves it).
template <class Held>
const Held& held_by(nb::handle object, const char* expected) {
  namespace bp = boost::python;
  bp::object held{bp::handle<>(bp::borrowed(object.ptr()))};
  bp::extract<const Held&> extracted(held);
  if (!extracted.check()) throw nb::type_error(expected);
  return extracted();
}

const pinocchio::Model& model_of(nb::handle object) {
  return held_by<pinocchio::Model>(object, "expected a pinocchio.Model");
}

const pinocchio::GeometryModel& geometry_of(nb::handle object) {
  return held_by<pinocchio::GeometryModel>(object, "expected a pinocchio.GeometryModel");
}

Eigen::VectorXd vector_of(const nb::ndarray<const double, nb::ndim<1>, nb::c_contig>& given) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(given.shape(0)));
  for (size_t i = 0; i < given.shape(0); ++i) q[static_cast<Eigen::Index>(i)] = given(i);
  return q;
}

Eigen::Vector3d point_of(const std::vector<double>& given) {
  if (given.size() != 3) throw nb::value_error("a point is 3 floats");
  return {given[0], given[1], given[2]};
}

template <class Item>
std::vector<Item> field(nb::handle tables, const char* name) {
  return nb::cast<std::vector<Item>>(tables.attr(name));
}

std::vector<Eigen::Vector3d> points(nb::handle tables, const char* name) {
  std::vector<Eigen::Vector3d> found;
  for (const auto& given : field<std::vector<double>>(tables, name))
    found.push_back(point_of(given));
  return found;
}

// (kind, dimensions, rotation row by row, centre), as CheckTables gives an obstacle.
using ObstacleArgs =
    std::tuple<int, std::vector<double>, std::vector<double>, std::vector<double>>;

Obstacle obstacle_of(const ObstacleArgs& given) {
  const auto& [kind, dimensions, rotation, translation] = given;
  if (kind < 0 || kind > 2 || dimensions.size() > 3 || rotation.size() != 9)
    throw nb::value_error("an obstacle is (kind 0-2, its dimensions, 9 floats, 3 floats)");
  Obstacle o;
  o.kind = kind;
  std::copy(dimensions.begin(), dimensions.end(), o.dimensions);
  for (int i = 0; i < 9; ++i) o.rotation(i / 3, i % 3) = rotation[i];
  o.translation = point_of(translation);
  return o;
}

// World.tables() (a CheckTables of plain lists) as the C++ World takes it.
Tables tables_of(nb::handle given) {
  Tables t;
  t.bodies = nb::cast<int>(given.attr("bodies"));
  t.required = field<double>(given, "required");
  t.scene_pairs = field<int>(given, "scene_pairs");
  t.centres = points(given, "centres");
  t.radii = field<double>(given, "radii");
  t.fixed = points(given, "fixed");
  t.firsts = field<int>(given, "firsts");
  t.seconds = field<int>(given, "seconds");
  t.reaches = field<double>(given, "reaches");
  t.scene_radii = field<double>(given, "scene_radii");
  t.joint_of = field<int>(given, "joint_of");
  t.weights = field<double>(given, "weights");
  for (const ObstacleArgs& obstacle : field<ObstacleArgs>(given, "obstacles"))
    t.obstacles.push_back(obstacle_of(obstacle));
  return t;
}

// Whether the tables are those of this model and GeometryModel (their sizes agree).
Tables checked(Tables t, const pinocchio::Model& model, const pinocchio::GeometryModel& geometry) {
  const size_t pairs = geometry.collisionPairs.size(), objects = geometry.ngeoms;
  const size_t nv = static_cast<size_t>(model.nv);
  const size_t obstacles = objects - static_cast<size_t>(t.bodies);
  const bool agree =
      t.bodies >= 0 && static_cast<size_t>(t.bodies) <= objects && t.required.size() == pairs &&
      t.firsts.size() == pairs && t.seconds.size() == pairs && t.reaches.size() == pairs &&
      t.centres.size() == objects && t.radii.size() == objects && t.fixed.size() == obstacles &&
      t.obstacles.size() == obstacles &&
      t.scene_radii.size() == t.scene_pairs.size() && t.joint_of.size() == nv &&
      t.weights.size() == nv;
  if (!agree) throw nb::value_error("the tables are not those of this World's GeometryModel");
  return t;
}

// A World's checks compiled (mmagents.scene.collisions.World's twin), over its own
// GeometryModel; it keeps the Python Model and GeometryModel alive.
class WorldChecks {
 public:
  WorldChecks(nb::object model, nb::object geometry, nb::handle tables)
      : model_ref_(std::move(model)),
        geometry_ref_(std::move(geometry)),
        world_(model_of(model_ref_), geometry_of(geometry_ref_),
               checked(tables_of(tables), model_of(model_ref_), geometry_of(geometry_ref_))) {}

  World& world() { return world_; }

  double reach(nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q_from,
               nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q_to) {
    const Eigen::VectorXd from = vector_of(q_from), to = vector_of(q_to);
    nb::gil_scoped_release free;
    return world_.reach(from, to);
  }

  double clearance(nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q) {
    const Eigen::VectorXd at = vector_of(q);
    nb::gil_scoped_release free;
    return world_.clearance(at);
  }

  // World.clearance's distance [m] and its pair's index (-1: an empty scene).
  std::pair<double, int> clearance_of(nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q) {
    const Eigen::VectorXd at = vector_of(q);
    nb::gil_scoped_release free;
    return world_.clearance_of(at);
  }

  bool admits(nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q) {
    const Eigen::VectorXd at = vector_of(q);
    nb::gil_scoped_release free;
    return world_.admits(at);
  }

  // Each pair's slack bounded below by its objects' boxes at q [m] (World::box_bound).
  std::vector<double> box_bounds(nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q) {
    const Eigen::VectorXd at = vector_of(q);
    nb::gil_scoped_release free;
    return world_.box_bounds(at);
  }

 private:
  nb::object model_ref_, geometry_ref_;
  World world_;
};

// One agent's policy from its Python description (kind, step, gain, cap, to_limit).
StepPolicy policy_of(const std::tuple<int, double, double, double, double>& given) {
  StepPolicy policy;
  policy.kind = static_cast<PolicyKind>(std::get<0>(given));
  policy.step = std::get<1>(given);
  policy.gain = std::get<2>(given);
  policy.cap = std::get<3>(given);
  policy.to_limit = std::get<4>(given);
  policy.reset();
  return policy;
}

using PolicyArgs = std::tuple<int, double, double, double, double>;
using Point = std::tuple<double, double, double>;
// A pose target's aim: (rotation row by row, weight, free axis or -1).
using AimArgs = std::tuple<std::vector<double>, double, int>;
// (is_base, index, idx_q, idx_v, prismatic, continuous, lower, upper, footstep, rotation,
// shortens)
using AgentArgs =
    std::tuple<bool, int, int, int, bool, bool, double, double, PolicyArgs, PolicyArgs, bool>;

// One attempt as the core runs it: what it is given (read with the GIL held) and what it
// finds (without it).
struct Job {
  Eigen::VectorXd q;  // the start's configuration
  State start;
  std::optional<Point> base;  // the start's base, as given
  Problem problem;
  std::vector<int> active;
  std::optional<double> clearance;           // the start's [m], with a world
  std::function<void(long, double)> progress;  // on_move, with the GIL taken; or none
  Outcome out;
  Vec3 effector{0.0, 0.0, 0.0};  // the end's position [m]
  Vec3 rpy{0.0, 0.0, 0.0};       // the end's roll, pitch, yaw [deg]
};

class Team {
 public:
  // names: each agent's name, in the plan's order; moves: each Move's name, as the enum
  // numbers them; state: the State type (a NamedTuple of base and joints).
  Team(nb::object model, pinocchio::FrameIndex frame, const std::vector<AgentArgs>& agents,
       std::vector<nb::object> names, std::vector<nb::object> moves, nb::type_object state,
       nb::type_object step)
      : model_ref_(std::move(model)),
        names_(std::move(names)),
        moves_(std::move(moves)),
        state_type_(std::move(state)),
        step_type_(std::move(step)) {
    if (names_.size() != agents.size()) throw nb::value_error("one name per agent");
    for (const nb::type_object* type : {&state_type_, &step_type_})
      if (!PyType_IsSubtype(reinterpret_cast<PyTypeObject*>(type->ptr()), &PyTuple_Type))
        throw nb::type_error("the State and Step types are tuples'");
    const pinocchio::Model& m = model_of(model_ref_);
    if (frame >= m.frames.size()) throw nb::index_error("no such frame");
    std::vector<Agent> team;
    for (const AgentArgs& given : agents) {
      Agent agent;
      std::tie(agent.is_base, agent.index, agent.idx_q, agent.idx_v, agent.prismatic,
               agent.continuous, agent.lower, agent.upper, std::ignore, std::ignore,
               agent.shortens) = given;
      agent.footstep = policy_of(std::get<8>(given));
      agent.rotation = policy_of(std::get<9>(given));
      places_.push_back(agent.is_base ? -1 : agent.index);
      team.push_back(agent);
    }
    supervisor_ = std::make_unique<Supervisor>(m, frame, std::move(team));
  }

  // One attempt, given and run in this call (the GIL released while it runs).
  nb::tuple run(nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q0,
                const std::vector<double>& joints, std::optional<Point> base, Point target,
                double epsilon, double z_min, double z_max, std::optional<AimArgs> aim,
                double epsilon_rot, long max_iterations, std::vector<int> active,
                std::optional<nb::callable> on_move, WorldChecks* world,
                std::optional<double> clearance, double seconds) {
    Job job = job_of(q0, joints, base, target, epsilon, z_min, z_max, aim, epsilon_rot,
                     max_iterations, std::move(active), clearance, seconds);
    job.progress = progress_of(on_move);
    {
      nb::gil_scoped_release free;
      compute(job, world == nullptr ? nullptr : &world->world());
    }
    return result_of(job);
  }

  // An attempt as run() is given it, read with the GIL held; its time budget of `seconds`
  // begins now.
  Job job_of(const nb::ndarray<const double, nb::ndim<1>, nb::c_contig>& q0,
             const std::vector<double>& joints, const std::optional<Point>& base,
             const Point& target, double epsilon, double z_min, double z_max,
             const std::optional<AimArgs>& aim, double epsilon_rot, long max_iterations,
             std::vector<int> active, std::optional<double> clearance, double seconds) const {
    const auto begun = std::chrono::steady_clock::now();  // the time budget's start
    Job job;
    job.q = vector_of(q0);
    job.start.joints = joints;
    job.base = base;
    if (base) job.start.base = {std::get<0>(*base), std::get<1>(*base), std::get<2>(*base)};
    job.problem = problem_of(target, epsilon, z_min, z_max, aim, epsilon_rot, max_iterations);
    if (std::isfinite(seconds)) {  // within +-1e9 s: a time_point's range, and forever enough
      job.problem.timed = true;
      job.problem.deadline =
          begun + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                      std::chrono::duration<double>(std::clamp(seconds, -1e9, 1e9)));
    }
    for (int place : active)
      if (place < 0 || static_cast<size_t>(place) >= names_.size())
        throw nb::index_error("an active agent's place is not in the team");
    job.active = std::move(active);
    job.clearance = clearance;
    return job;
  }

  // The attempt's rounds, without the GIL (and without Python, but for job.progress).
  void compute(Job& job, World* world) {
    job.out = supervisor_->run(job.q, job.start, job.problem, job.active, job.progress, world,
                               job.clearance);
    // The end's placement, as Solver._solution finds it for the Python agents' outcome,
    // and its roll, pitch, yaw as rotations.rpy_deg makes them (pin.rpy.matrixToRpy,
    // then math.degrees).
    const pinocchio::SE3& end = supervisor_->kinematics().placement(job.out.q);
    const auto& t = end.translation();
    job.effector = {t[0], t[1], t[2]};
    const Eigen::Vector3d angles = pinocchio::rpy::matrixToRpy(end.rotation());
    job.rpy = {degrees(angles[0]), degrees(angles[1]), degrees(angles[2])};
  }

  // What run() returns of a computed job, made with the GIL held.
  nb::tuple result_of(const Job& job) const {
    const Outcome& out = job.out;
    nb::list failures;
    for (const Failure& f : out.failures)
      failures.append(nb::make_tuple(f.agent, f.round, f.reason, f.proposed, f.checked));
    nb::list counts;
    for (long count : out.counts) counts.append(count);
    nb::object least = out.clearance ? nb::object(nb::float_(*out.clearance)) : nb::none();
    const auto [steps, moves, trajectory] = steps_of(out, job.start.joints, job.base);
    // The start's distance [mm] and orientation error [deg], as the Solution reports them.
    const bool pose = !out.errors.empty();
    const double start_mm = millimetres(pose ? out.errors[0][0] : out.f_obj_init);
    nb::object start_deg = pose ? nb::object(nb::float_(degrees(out.errors[0][1]))) : nb::none();
    nb::object place = nb::make_tuple(job.effector.x, job.effector.y, job.effector.z);
    nb::object turn = nb::make_tuple(job.rpy.x, job.rpy.y, job.rpy.z);
    return nb::make_tuple(static_cast<int>(out.status), out.f_obj_init, out.f_obj, steps,
                          start_mm, start_deg, moves, trajectory, failures, out.rounds, counts,
                          least, place, turn);
  }

 private:
  // The attempt's problem, from its parts as CompiledRuntime.run_attempt gives them.
  static Problem problem_of(const Point& target, double epsilon, double z_min, double z_max,
                            const std::optional<AimArgs>& aim, double epsilon_rot,
                            long max_iterations) {
    Problem problem;
    problem.target = {std::get<0>(target), std::get<1>(target), std::get<2>(target)};
    problem.epsilon = epsilon;
    problem.z_min = z_min;
    problem.z_max = z_max;
    problem.epsilon_rot = epsilon_rot;
    problem.max_iterations = max_iterations;
    if (aim) {
      const std::vector<double>& rotation = std::get<0>(*aim);
      if (rotation.size() != 9) throw nb::value_error("an aim's rotation is 9 floats");
      problem.aim.set = true;
      std::copy(rotation.begin(), rotation.end(), problem.aim.rotation.begin());
      problem.aim.weight = std::get<1>(*aim);
      problem.aim.free = std::get<2>(*aim);
    }
    return problem;
  }

  // on_move, called with the GIL held.
  static std::function<void(long, double)> progress_of(const std::optional<nb::callable>& on_move) {
    if (!on_move) return {};
    nb::callable callback = *on_move;
    return [callback](long moves, double f_obj) {
      nb::gil_scoped_acquire hold;
      callback(moves, f_obj);
    };
  }

  // A length [m] in [mm] and an angle [rad] in [deg], as units.length_from_si and
  // math.degrees make them (x * 1000.0, x * (180 / pi)).
  static double millimetres(double metres) { return metres * 1000.0; }
  static double degrees(double radians) { return radians * (180.0 / M_PI); }

  // A tuple (or a tuple subtype's instance, by its own alloc as tuple.__new__ makes one) of
  // the given items, stolen. Its items hold no container that could refer back to it
  // (floats, strings, None and such tuples), so it is untracked by the cycle collector at
  // once, as CPython's collector untracks such a plain tuple at its first pass (and never
  // a subtype's): a solve's thousands of steps and states are not traversed pass after pass.
  // An item made for it that is NULL (no memory) releases the others and raises.
  static PyObject* atomic_tuple(PyTypeObject* type, std::initializer_list<PyObject*> items) {
    const auto n = static_cast<Py_ssize_t>(items.size());
    const bool whole = std::none_of(items.begin(), items.end(),
                                    [](PyObject* item) { return item == nullptr; });
    PyObject* made = whole ? allocated(type, n) : nullptr;
    if (made == nullptr) {
      for (PyObject* item : items) Py_XDECREF(item);
      throw nb::python_error();
    }
    Py_ssize_t i = 0;
    for (PyObject* item : items) PyTuple_SET_ITEM(made, i++, item);
    PyObject_GC_UnTrack(made);
    return made;
  }

  // An empty tuple of n items of `type` (a tuple subtype's by its own alloc, as
  // tuple.__new__ makes one; setup.py builds no core for Python 3.14, whose tuples cache a
  // hash that tuple.__new__ alone marks unknown after the alloc).
  static PyObject* allocated(PyTypeObject* type, Py_ssize_t n) {
    return type == &PyTuple_Type ? PyTuple_New(n) : type->tp_alloc(type, n);
  }

  // A State's base (x [m], y [m], theta [rad]): a plain tuple of floats, untracked.
  static nb::object base_of(double x, double y, double theta) {
    return nb::steal(atomic_tuple(
        &PyTuple_Type, {PyFloat_FromDouble(x), PyFloat_FromDouble(y), PyFloat_FromDouble(theta)}));
  }

  // What the Solution holds of the steps, as Python objects: each one's Step (agent, move,
  // distance [mm], orientation error [deg] or None), the moves per agent (each at its
  // first move, as the Python supervisor counts them), and the State after each. An
  // unmoved value is the previous state's own object, as State.with_joint shares them.
  std::tuple<nb::object, nb::dict, nb::object> steps_of(const Outcome& out,
                                                       const std::vector<double>& joints,
                                                       const std::optional<Point>& base) const {
    const auto n = static_cast<Py_ssize_t>(out.steps.size());
    const bool pose = !out.errors.empty();
    nb::object steps = nb::steal(PyTuple_New(n));
    nb::object trajectory = nb::steal(PyTuple_New(n));
    if (!steps.is_valid() || !trajectory.is_valid()) throw nb::python_error();
    std::vector<nb::object> values;
    for (double value : joints) values.push_back(nb::float_(value));
    nb::object place = nb::none();
    if (base) place = base_of(std::get<0>(*base), std::get<1>(*base), std::get<2>(*base));
    std::vector<long> counts(names_.size(), 0);
    std::vector<int> order;  // the agents by their first move
    auto* state_type = reinterpret_cast<PyTypeObject*>(state_type_.ptr());
    auto* step_type = reinterpret_cast<PyTypeObject*>(step_type_.ptr());
    for (Py_ssize_t i = 0; i < n; ++i) {
      const Step& step = out.steps[static_cast<size_t>(i)];
      const Proposal& p = step.proposal;
      const auto agent = static_cast<size_t>(p.agent);
      if (counts[agent]++ == 0) order.push_back(p.agent);
      // The Python Solution's distance is the position error (for a pose, not f_Obj).
      const auto k = static_cast<size_t>(i) + 1;
      PyObject* angle = pose ? PyFloat_FromDouble(degrees(out.errors[k][1])) : Py_NewRef(Py_None);
      const double distance = pose ? out.errors[k][0] : step.f_obj;
      PyTuple_SET_ITEM(steps.ptr(), i,
                       atomic_tuple(step_type, {names_[agent].inc_ref().ptr(),
                                                moves_[static_cast<size_t>(p.move)].inc_ref().ptr(),
                                                PyFloat_FromDouble(millimetres(distance)), angle}));
      const int index = places_[agent];
      if (index < 0)
        place = base_of(p.base.x, p.base.y, p.base.theta);
      else
        values[static_cast<size_t>(index)] = nb::float_(p.value);
      nb::object fields = nb::steal(PyTuple_New(static_cast<Py_ssize_t>(values.size())));
      if (!fields.is_valid()) throw nb::python_error();
      for (size_t j = 0; j < values.size(); ++j)
        PyTuple_SET_ITEM(fields.ptr(), static_cast<Py_ssize_t>(j), values[j].inc_ref().ptr());
      PyObject_GC_UnTrack(fields.ptr());
      PyTuple_SET_ITEM(trajectory.ptr(), i,
                       atomic_tuple(state_type, {place.inc_ref().ptr(), fields.release().ptr()}));
    }
    PyObject_GC_UnTrack(steps.ptr());  // of Steps and States alone: as atomic as they are
    PyObject_GC_UnTrack(trajectory.ptr());
    nb::dict moves;
    for (int agent : order) {
      const auto place = static_cast<size_t>(agent);
      moves[names_[place]] = counts[place];
    }
    return {steps, moves, trajectory};
  }

 private:
  nb::object model_ref_;  // keeps the Python Model (and so the C++ one) alive
  std::vector<nb::object> names_, moves_;
  nb::type_object state_type_, step_type_;
  std::vector<int> places_;  // each agent's joint value in a State, -1 for the base agent
  std::unique_ptr<Supervisor> supervisor_;
};

// Attempts run by workers, a Team (and a World twin) each: threads of their own, and the
// Python thread (CorePool's) that gives the attempts and takes them back, which runs one
// itself while none is done. The workers never hold the GIL, so that thread's Python runs
// while they compute.
class Pool {
 public:
  explicit Pool(std::vector<nb::object> teams) : teams_ref_(std::move(teams)) {
    if (teams_ref_.empty()) throw nb::value_error("a pool needs a team for each worker");
    for (const nb::object& team : teams_ref_) teams_.push_back(nb::cast<Team*>(team));
    const size_t threads = teams_.size() - 1;  // and the caller, the last
    workers_ = std::make_unique<Workers<Task>>(threads, [this](size_t w, Task& task) {
      teams_[w]->compute(task.job, task.worlds.empty() ? nullptr : task.worlds[w]);
    });
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;
  ~Pool() { close(); }

  // An attempt, as Team.run takes it but for on_move, for the first worker free; `worlds`
  // none, or one World twin for each worker.
  void submit(nb::object tag, nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q0,
              const std::vector<double>& joints, std::optional<Point> base, Point target,
              double epsilon, double z_min, double z_max, std::optional<AimArgs> aim,
              double epsilon_rot, long max_iterations, std::vector<int> active,
              std::vector<nb::object> worlds, std::optional<double> clearance, double seconds) {
    if (!workers_) throw nb::value_error("the pool is closed");
    if (!worlds.empty() && worlds.size() != teams_.size())
      throw nb::value_error("one World twin for each worker, or none");
    auto task = std::make_unique<Task>();
    task->job = teams_[0]->job_of(q0, joints, base, target, epsilon, z_min, z_max, aim,
                                  epsilon_rot, max_iterations, std::move(active), clearance,
                                  seconds);
    for (const nb::object& world : worlds)
      task->worlds.push_back(&nb::cast<WorldChecks&>(world).world());
    task->tag = std::move(tag);
    task->worlds_ref = std::move(worlds);
    workers_->give(std::move(task));
  }

  // The attempts submitted and not yet taken back by next().
  size_t pending() const { return workers_ ? workers_->pending() : 0; }

  // (tag, what Team.run returns) of the next attempt done, or run here while none is: the
  // GIL released meanwhile. One thread at a time takes (the caller's Team is one).
  nb::tuple next() {
    Workers<Task>::Done done;
    bool none = false;
    {
      nb::gil_scoped_release free;
      std::lock_guard<std::mutex> taking(calling_);
      none = !workers_ || workers_->pending() == 0;
      if (!none) done = workers_->take();
    }
    if (none) throw nb::value_error("no attempt is pending");
    if (done.second) std::rethrow_exception(done.second);
    return nb::make_tuple(done.first->tag, teams_[0]->result_of(done.first->job));
  }

  // The workers stopped and joined, and the Teams let go of, once no thread takes; the
  // attempts not taken back are dropped.
  void close() {
    std::unique_lock<std::mutex> taking(calling_, std::defer_lock);
    {
      nb::gil_scoped_release free;
      taking.lock();  // then the GIL again: a thread waiting to take holds no GIL
      if (workers_) workers_->stop();
    }
    workers_.reset();  // its tasks' Python objects let go of, with the GIL held
    teams_.clear();
    teams_ref_.clear();
  }

 private:
  struct Task {
    Job job;
    std::vector<World*> worlds;
    nb::object tag;
    std::vector<nb::object> worlds_ref;  // keeps the twins alive
  };

  std::vector<nb::object> teams_ref_;  // keeps the Teams alive
  std::vector<Team*> teams_;
  std::unique_ptr<Workers<Task>> workers_;
  std::mutex calling_;  // held by the thread in next() or close()
};

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "The agents' rounds compiled (mmagents.runtimes.compiled is its Python face).";
  m.attr("pinocchio_version") = PINOCCHIO_VERSION;
  // The interface mmagents/runtimes/compiled.py calls (its CORE_API): 2 added run's seconds,
  // 3 the Solution's Steps made here (Team's step type; run's start_mm, start_deg), 4 the
  // end's effector position [m] and roll, pitch, yaw [deg], 5 the World's tables without
  // `turning` (motions.DIP_M's advancement needs no turn), 6 the motion checks' planes
  // between convex shapes (motions.closing) and GJK started along a motion where it ended,
  // 7 the Pool of worker threads, 8 World.admits and World.clearance_of (a restart's start),
  // 9 World.box_bounds (the pairs' slack bounded by their boxes, which spares measures).
  m.attr("API") = 9;
  m.attr("coal_version") = COAL_VERSION;
  m.attr("boost_version") = BOOST_LIB_VERSION;
  nb::class_<WorldChecks>(m, "World")
      .def(nb::init<nb::object, nb::object, nb::handle>(), nb::arg("model"), nb::arg("geometry"),
           nb::arg("tables"))
      .def("reach", &WorldChecks::reach, nb::arg("q_from"), nb::arg("q_to"))
      .def("clearance", &WorldChecks::clearance, nb::arg("q"))
      .def("clearance_of", &WorldChecks::clearance_of, nb::arg("q"))
      .def("admits", &WorldChecks::admits, nb::arg("q"))
      .def("box_bounds", &WorldChecks::box_bounds, nb::arg("q"));
  nb::class_<Team>(m, "Team")
      .def(nb::init<nb::object, pinocchio::FrameIndex, const std::vector<AgentArgs>&,
                    std::vector<nb::object>, std::vector<nb::object>, nb::type_object,
                    nb::type_object>(),
           nb::arg("model"), nb::arg("frame"), nb::arg("agents"), nb::arg("names"),
           nb::arg("moves"), nb::arg("state"), nb::arg("step"))
      .def("run", &Team::run, nb::arg("q0"), nb::arg("joints"), nb::arg("base").none(),
           nb::arg("target"), nb::arg("epsilon"), nb::arg("z_min"), nb::arg("z_max"),
           nb::arg("aim").none(), nb::arg("epsilon_rot"), nb::arg("max_iterations"),
           nb::arg("active"), nb::arg("on_move").none(), nb::arg("world").none(),
           nb::arg("clearance").none(), nb::arg("seconds") = INFINITY);
  nb::class_<Pool>(m, "Pool")
      .def(nb::init<std::vector<nb::object>>(), nb::arg("teams"))
      .def("submit", &Pool::submit, nb::arg("tag"), nb::arg("q0"), nb::arg("joints"),
           nb::arg("base").none(), nb::arg("target"), nb::arg("epsilon"), nb::arg("z_min"),
           nb::arg("z_max"), nb::arg("aim").none(), nb::arg("epsilon_rot"),
           nb::arg("max_iterations"), nb::arg("active"), nb::arg("worlds"),
           nb::arg("clearance").none(), nb::arg("seconds") = INFINITY)
      .def("pending", &Pool::pending)
      .def("next", &Pool::next)
      .def("close", &Pool::close);
}
