// mmagents.runtimes._core: the compiled agents, bound with nanobind. The Robot's own
// Pinocchio Model comes in through its Boost.Python object (the one the hardened loader
// built: the URDF is never read here); a whole attempt runs in one call, the GIL released.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <boost/python.hpp>
#include <boost/version.hpp>
#include <coal/config.hh>
#include <pinocchio/config.hpp>

#include <memory>
#include <string>

#include "supervisor.hpp"

namespace nb = nanobind;
using namespace mmagents;

namespace {

// The C++ Model inside a pinocchio.Model (Boost.Python's registry resolves it).
const pinocchio::Model& model_of(nb::handle object) {
  namespace bp = boost::python;
  bp::object held{bp::handle<>(bp::borrowed(object.ptr()))};
  bp::extract<const pinocchio::Model&> extracted(held);
  if (!extracted.check()) throw nb::type_error("expected a pinocchio.Model");
  return extracted();
}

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
// (is_base, index, idx_q, idx_v, prismatic, continuous, lower, upper, footstep, rotation)
using AgentArgs =
    std::tuple<bool, int, int, int, bool, bool, double, double, PolicyArgs, PolicyArgs>;

class Team {
 public:
  Team(nb::object model, pinocchio::FrameIndex frame, const std::vector<AgentArgs>& agents,
       std::vector<int> joint_q, std::vector<int> joint_continuous, int base_q)
      : model_ref_(std::move(model)) {
    const pinocchio::Model& m = model_of(model_ref_);
    if (frame >= m.frames.size()) throw nb::index_error("no such frame");
    std::vector<Agent> team;
    for (const AgentArgs& given : agents) {
      Agent agent;
      std::tie(agent.is_base, agent.index, agent.idx_q, agent.idx_v, agent.prismatic,
               agent.continuous, agent.lower, agent.upper, std::ignore, std::ignore) = given;
      agent.footstep = policy_of(std::get<8>(given));
      agent.rotation = policy_of(std::get<9>(given));
      team.push_back(agent);
    }
    supervisor_ = std::make_unique<Supervisor>(m, frame, std::move(team), std::move(joint_q),
                                               std::move(joint_continuous), base_q);
  }

  nb::tuple run(nb::ndarray<const double, nb::ndim<1>, nb::c_contig> q0,
                const std::vector<double>& joints, std::optional<std::tuple<double, double, double>> base,
                std::tuple<double, double, double> target, double epsilon, double z_min,
                double z_max, std::optional<std::tuple<std::vector<double>, double, int>> aim,
                double epsilon_rot, long max_iterations, std::vector<int> active,
                std::optional<nb::callable> on_move) {
    Eigen::VectorXd q(static_cast<Eigen::Index>(q0.shape(0)));
    for (size_t i = 0; i < q0.shape(0); ++i) q[static_cast<Eigen::Index>(i)] = q0(i);
    State start;
    start.joints = joints;
    if (base) start.base = {std::get<0>(*base), std::get<1>(*base), std::get<2>(*base)};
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
    std::function<void(long, double)> progress;
    if (on_move) {
      nb::callable callback = *on_move;
      progress = [callback](long moves, double f_obj) {
        nb::gil_scoped_acquire hold;
        callback(moves, f_obj);
      };
    }
    Outcome out;
    {
      nb::gil_scoped_release free;
      out = supervisor_->run(q, start, problem, std::move(active), progress);
    }
    // The steps (agents, moves, f_Obj [m], a list each), and the states after each as (base, joints) pairs
    // (the State's fields): an unmoved value is the previous state's own object, as
    // State.with_joint shares them.
    nb::list agents, moves, f_objs, trajectory;
    std::vector<nb::object> values;
    for (double value : joints) values.push_back(nb::float_(value));
    nb::object place = base ? nb::object(nb::make_tuple(std::get<0>(*base), std::get<1>(*base),
                                                        std::get<2>(*base)))
                            : nb::none();
    for (const Step& step : out.steps) {
      const Proposal& p = step.proposal;
      agents.append(p.agent);
      moves.append(static_cast<int>(p.move));
      f_objs.append(step.f_obj);
      const int index = supervisor_->index_of(p.agent);
      if (index < 0)
        place = nb::make_tuple(p.base.x, p.base.y, p.base.theta);
      else
        values[static_cast<size_t>(index)] = nb::float_(p.value);
      nb::object state = nb::steal(PyTuple_New(static_cast<Py_ssize_t>(values.size())));
      for (size_t i = 0; i < values.size(); ++i)
        PyTuple_SET_ITEM(state.ptr(), static_cast<Py_ssize_t>(i), values[i].inc_ref().ptr());
      trajectory.append(nb::make_tuple(place, state));
    }
    nb::list errors;
    for (const auto& e : out.errors) errors.append(nb::make_tuple(e[0], e[1]));
    nb::list failures;
    for (const Failure& f : out.failures)
      failures.append(nb::make_tuple(f.agent, f.round, f.reason, f.proposed, f.checked));
    nb::list counts;
    for (long count : out.counts) counts.append(count);
    return nb::make_tuple(static_cast<int>(out.status), out.f_obj_init, out.f_obj,
                          nb::make_tuple(agents, moves, f_objs), trajectory, errors, failures, out.rounds, counts);
  }

 private:
  nb::object model_ref_;  // keeps the Python Model (and so the C++ one) alive
  std::unique_ptr<Supervisor> supervisor_;
};

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "The agents' rounds compiled (mmagents.runtimes.compiled is its Python face).";
  m.attr("pinocchio_version") = PINOCCHIO_VERSION;
  m.attr("coal_version") = COAL_VERSION;
  m.attr("boost_version") = BOOST_LIB_VERSION;
  nb::class_<Team>(m, "Team")
      .def(nb::init<nb::object, pinocchio::FrameIndex, const std::vector<AgentArgs>&,
                    std::vector<int>, std::vector<int>, int>(),
           nb::arg("model"), nb::arg("frame"), nb::arg("agents"), nb::arg("joint_q"),
           nb::arg("joint_continuous"), nb::arg("base_q"))
      .def("run", &Team::run, nb::arg("q0"), nb::arg("joints"), nb::arg("base").none(),
           nb::arg("target"), nb::arg("epsilon"), nb::arg("z_min"), nb::arg("z_max"),
           nb::arg("aim").none(), nb::arg("epsilon_rot"), nb::arg("max_iterations"),
           nb::arg("active"), nb::arg("on_move").none());
}
