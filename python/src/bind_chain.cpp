// Python bindings of the N-joint serial chain (rac/chain/*.hpp): SerialChain, the
// chain of 1 to kMaxJoints (12) joints with the count read from the description at run
// time (SerialChain<kDynamicJoints>: storage for the maximum inline, no heap), built by
// serial_chain(description). Thin: every equation lives
// in cpp/include/rac/chain/; here only conversion and validation messages. rac.Arm
// (python/rac/arm.py) is the documented Python interface on top.
//
// Arrays in: anything numpy converts to float64 of the stated shape; a wrong shape or a
// non-finite entry is a ValueError naming the argument (a NaN is never passed on).
// Arrays out: new float64 numpy arrays (row-major copies).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "convert.hpp"
#include "rac/chain/chain.hpp"
#include "rac/task/default_gains.hpp"

namespace py = pybind11;
using namespace rac;

void bind_chain(py::module_& m);

namespace {

using namespace racpy;

/// A model and its workspace (one per Python object; calls hold the GIL).
template <int N>
struct PyChain {
  SerialChain<N> model;
  ChainData<N> data;
  explicit PyChain(const ChainDescription& d) : model(d) {}
  explicit PyChain(SerialChain<N> m) : model(std::move(m)) {}

  ChainParams<N> theta_or_model(py::handle theta) const {
    if (theta.is_none()) return model.parameters();
    return read_vector<ChainParams<N>>(theta, "theta", 10 * model.dof());
  }
};

template <int N>
void bind_n(py::module_& m) {
  using C = PyChain<N>;
  using V = JointVec<N>;
  const std::string cls = "SerialChain";
  const std::string doc = std::string("The ") +
                          "serial chain of 1 to 12 joints, their count chosen at run time (rac/chain/model.hpp) and its workspace. Built by "
                          "serial_chain(description); rac.Arm is the documented interface.";
  py::class_<C>(m, cls.c_str(), doc.c_str())
      .def_property_readonly("dof", [](const C& c) { return c.model.dof(); })
      .def_property_readonly("name", [](const C& c) { return c.model.name(); })
      .def_property_readonly("joint_names", [](const C& c) { return c.model.joint_names(); })
      .def_property_readonly("link_names", [](const C& c) {
        std::vector<std::string> r;
        for (int i = 0; i < c.model.dof(); ++i) r.push_back(c.model.link_name(i));
        return r;
      })
      .def_property_readonly("joint_types", [](const C& c) {
        std::vector<std::string> r;
        for (int i = 0; i < c.model.dof(); ++i) r.push_back(c.model.is_revolute(i) ? "revolute" : "prismatic");
        return r;
      })
      .def_property_readonly("lower", [](const C& c) { return out(c.model.lower()); })
      .def_property_readonly("upper", [](const C& c) { return out(c.model.upper()); })
      .def_property_readonly("velocity_limit", [](const C& c) { return out(c.model.velocity_limit()); })
      .def_property_readonly("effort_limit", [](const C& c) { return out(c.model.effort_limit()); })
      .def_property_readonly("damping", [](const C& c) { return out(c.model.damping()); })
      .def_property_readonly("friction", [](const C& c) { return out(c.model.friction()); })
      .def_property_readonly("gravity", [](const C& c) { return out(c.model.gravity()); })
      .def_property_readonly("tip", [](const C& c) { return transform_array(c.model.tip()); })
      .def("parameters", [](const C& c) { return out(c.model.parameters()); }, "The 10N inertial parameters.")
      .def("description", [](const C& c) { return description_to_dict(c.model.description()); },
           "The (validated) description as a dict.")
      .def("forward_kinematics", [](C& c, py::handle q) {
             forward_kinematics(c.model, c.data, read_vector<V>(q, "q", c.model.dof()));
             return transform_array(tip_pose(c.model, c.data));
           }, py::arg("q"), "Tip pose in the base frame (4, 4).")
      .def("link_poses", [](C& c, py::handle q) {
             forward_kinematics(c.model, c.data, read_vector<V>(q, "q", c.model.dof()));
             const int n = c.model.dof();
             py::array_t<double> a({n, 4, 4});
             for (int i = 0; i < n; ++i) {
               py::array_t<double> T = transform_array(c.data.oMi[static_cast<std::size_t>(i)]);
               std::copy(T.data(), T.data() + 16, a.mutable_data() + 16 * i);
             }
             return a;
           }, py::arg("q"), "Poses of the joint frames F_1..F_N in the base frame (N, 4, 4).")
      .def("jacobian", [](C& c, py::handle q) {
             ChainJacobian<N> J;
             tip_jacobian(c.model, c.data, read_vector<V>(q, "q", c.model.dof()), J);
             return out_mat(J);
           }, py::arg("q"), "Tip Jacobian (6, N), rows [linear; angular], base-frame axes.")
      .def("bias_acceleration", [](C& c, py::handle q, py::handle qd) {
             return out(tip_bias_acceleration(c.model, c.data, read_vector<V>(q, "q", c.model.dof()), read_vector<V>(qd, "qd", c.model.dof())));
           }, py::arg("q"), py::arg("qd"), "Jdot qd of the tip (6,), [linear; angular].")
      .def("rnea", [](C& c, py::handle q, py::handle qd, py::handle qdd, py::handle theta) {
             return out(rnea(c.model, c.data, c.theta_or_model(theta), read_vector<V>(q, "q", c.model.dof()), read_vector<V>(qd, "qd", c.model.dof()),
                             read_vector<V>(qdd, "qdd", c.model.dof())));
           }, py::arg("q"), py::arg("qd"), py::arg("qdd"), py::arg("theta") = py::none())
      .def("rnea_slotine_li", [](C& c, py::handle q, py::handle qd, py::handle v, py::handle a, py::handle theta) {
             return out(rnea_slotine_li(c.model, c.data, c.theta_or_model(theta), read_vector<V>(q, "q", c.model.dof()), read_vector<V>(qd, "qd", c.model.dof()),
                                        read_vector<V>(v, "v", c.model.dof()), read_vector<V>(a, "a", c.model.dof())));
           }, py::arg("q"), py::arg("qd"), py::arg("v"), py::arg("a"), py::arg("theta") = py::none())
      .def("regressor_slotine_li", [](C& c, py::handle q, py::handle qd, py::handle v, py::handle a) {
             ChainRegressor<N> Y;
             regressor_slotine_li(c.model, c.data, read_vector<V>(q, "q", c.model.dof()), read_vector<V>(qd, "qd", c.model.dof()), read_vector<V>(v, "v", c.model.dof()),
                                  read_vector<V>(a, "a", c.model.dof()), Y);
             return out_mat(Y);
           }, py::arg("q"), py::arg("qd"), py::arg("v"), py::arg("a"))
      .def("momentum_regressors", [](C& c, py::handle q, py::handle qd) {
             ChainRegressor<N> YM, Y2;
             momentum_regressors(c.model, c.data, read_vector<V>(q, "q", c.model.dof()), read_vector<V>(qd, "qd", c.model.dof()),
                                 YM, Y2);
             return py::make_tuple(out_mat(YM), out_mat(Y2));
           }, py::arg("q"), py::arg("qd"))
      .def("mass_matrix", [](C& c, py::handle q, py::handle theta) {
             JointMat<N> M;
             crba(c.model, c.data, c.theta_or_model(theta), read_vector<V>(q, "q", c.model.dof()), M);
             return out_mat(M);
           }, py::arg("q"), py::arg("theta") = py::none())
      .def("coriolis_matrix", [](C& c, py::handle q, py::handle qd, py::handle theta) {
             JointMat<N> Cm;
             coriolis_matrix(c.model, c.data, c.theta_or_model(theta), read_vector<V>(q, "q", c.model.dof()), read_vector<V>(qd, "qd", c.model.dof()), Cm);
             return out_mat(Cm);
           }, py::arg("q"), py::arg("qd"), py::arg("theta") = py::none())
      .def("gravity_torque", [](C& c, py::handle q, py::handle theta) {
             return out(gravity_torque(c.model, c.data, c.theta_or_model(theta), read_vector<V>(q, "q", c.model.dof())));
           }, py::arg("q"), py::arg("theta") = py::none())
      .def("aba", [](C& c, py::handle q, py::handle qd, py::handle tau, py::handle theta) {
             return out(aba(c.model, c.data, c.theta_or_model(theta), read_vector<V>(q, "q", c.model.dof()), read_vector<V>(qd, "qd", c.model.dof()),
                            read_vector<V>(tau, "tau", c.model.dof())));
           }, py::arg("q"), py::arg("qd"), py::arg("tau"), py::arg("theta") = py::none())
      .def("forward_dynamics_crba", [](C& c, py::handle q, py::handle qd, py::handle tau, py::handle theta) {
             return out(forward_dynamics_crba(c.model, c.data, c.theta_or_model(theta), read_vector<V>(q, "q", c.model.dof()),
                                              read_vector<V>(qd, "qd", c.model.dof()), read_vector<V>(tau, "tau", c.model.dof())));
           }, py::arg("q"), py::arg("qd"), py::arg("tau"), py::arg("theta") = py::none())
      .def("friction_torque", [](C& c, py::handle qd, double eps) {
             if (!(eps >= 0.0) || !std::isfinite(eps)) throw py::value_error("eps must be finite and >= 0");
             return out(friction_torque(c.model, read_vector<V>(qd, "qd", c.model.dof()), eps));
           }, py::arg("qd"), py::arg("eps") = 0.0)
      .def("with_parameters", [](const C& c, py::handle theta) {
             return std::make_unique<C>(c.model.with_parameters(read_vector<ChainParams<N>>(theta, "theta", 10 * c.model.dof())));
           }, py::arg("theta"))
      .def("with_payload", [](const C& c, py::handle p) {
             return std::make_unique<C>(c.model.with_payload(read_vec<10>(p, "payload")));
           }, py::arg("payload"), "A copy with 10 payload parameters (tip frame, about its origin) added to link N.")
      .def("payload_in_last_frame", [](const C& c, py::handle p) {
             return out(c.model.payload_in_last_frame(read_vec<10>(p, "payload")));
           }, py::arg("payload"))
      .def("scaled", [](const C& c, double s) { return std::make_unique<C>(c.model.scaled(s)); }, py::arg("s"))
      .def("check_state", [](const C& c, py::handle q, py::handle qd) {
             return check_state(c.model, read_vector<V>(q, "q", c.model.dof(), false), read_vector<V>(qd, "qd", c.model.dof(), false));
           }, py::arg("q"), py::arg("qd"),
           "Status word of (q, qd) (rac/chain/limits.hpp): non-finite fault, position/velocity limit bits.")
      .def("check_effort", [](const C& c, py::handle tau) {
             return check_effort(c.model, read_vector<V>(tau, "tau", c.model.dof(), false));
           }, py::arg("tau"), "Status word of tau: non-finite fault, effort limit bit.")
      .def("base_parameters", [](const C& c, int samples, unsigned seed, double tol) {
             const BaseParameters<N> bp(c.model, samples, seed, tol);
             py::dict d;
             d["rank"] = bp.rank();
             d["independent"] = bp.independent();
             d["dependent"] = bp.dependent();
             const Eigen::MatrixXd P = bp.map();
             d["map"] = out_mat(P);
             d["residual"] = bp.residual();
             return d;
           }, py::arg("samples") = 50, py::arg("seed") = 1u, py::arg("tol") = 1e-9,
           "Identifiable parameters (rac/chain/base_parameters.hpp): rank, independent and dependent "
           "columns, the (rank, 10N) map P with theta_b = P theta, and the fit residual.")
      .def("default_gains", [](const C& c, py::handle q0, double dt, double rated_payload, double stated_error,
                               int task_dim) {
             DefaultGainsOptions o;
             o.dt = dt;
             o.rated_payload = rated_payload;
             o.stated_error = stated_error;
             o.task_dim = task_dim;
             DefaultGains g;
             try {
               g = default_gains(c.model, read_vector<V>(q0, "q0", c.model.dof()), o);
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
             py::dict d;
             d["alpha"] = g.alpha;
             d["K"] = out(g.K);
             d["K_matrix"] = out_mat(g.K_matrix);
             d["rho"] = g.rho;
             d["boundary_layer"] = g.boundary_layer;
             d["Gamma"] = out_mat(g.Gamma);
             d["P_min"] = out(g.P_min);
             d["P_max"] = out(g.P_max);
             d["tau_max"] = out(g.tau_max);
             d["singular_threshold"] = g.singular_threshold;
             d["damping"] = g.damping;
             d["posture_gain"] = g.posture_gain;
             d["q_posture"] = out(g.q_posture);
             return d;
           }, py::arg("q0"), py::arg("dt"), py::arg("rated_payload"), py::arg("stated_error"), py::arg("task_dim"),
           "Gains and priors of the task-space controller on this (nominal) arm at q0 (rac/task/default_gains.hpp).")
      .def("plant", [](const C& c, double dt, int substeps, double coulomb_eps, bool friction, const std::string& method) {
             ChainPlantConfig cfg;
             cfg.dt = dt;
             cfg.substeps = substeps;
             cfg.coulomb_eps = coulomb_eps;
             cfg.friction = friction;
             if (method == "aba") {
               cfg.method = ForwardDynamicsMethod::aba;
             } else if (method == "crba") {
               cfg.method = ForwardDynamicsMethod::crba_cholesky;
             } else {
               throw py::value_error("method must be 'aba' or 'crba' (got '" + method + "')");
             }
             return std::make_unique<ChainPlant<N>>(c.model, cfg);
           }, py::arg("dt") = 1e-3, py::arg("substeps") = 1, py::arg("coulomb_eps") = 1e-2, py::arg("friction") = true,
           py::arg("method") = "aba", "A ChainPlantN simulating this arm (rac/chain/plant.hpp).");

  using P = ChainPlant<N>;
  const std::string pcls = "ChainPlant";
  py::class_<P>(m, pcls.c_str(),
                "The simulated arm (rac/chain/plant.hpp): RK4 with substeps, joint friction, a payload switched "
                "in at a given time, limits reported in the status word (never clamped). Made by Arm.plant().")
      .def("reset", [](P& p, py::handle q, py::handle qd, double t) {
             p.reset(read_vector<V>(q, "q", p.model().dof()), read_vector<V>(qd, "qd", p.model().dof()), t);
           }, py::arg("q"), py::arg("qd"), py::arg("t") = 0.0, "Set the state q [rad or m], qd, time t [s].")
      .def("step", [](P& p, py::handle tau, py::handle tau_ext) {
             const V u = read_vector<V>(tau, "tau", p.model().dof(), false);
             return tau_ext.is_none() ? p.step(u) : p.step(u, read_vector<V>(tau_ext, "tau_ext", p.model().dof(), false));
           }, py::arg("tau"), py::arg("tau_ext") = py::none(),
           "One step of dt under the drive torque tau (+ an external joint torque); returns the status word "
           "(a non-finite torque: kFaultNonFinite, state untouched).")
      .def("acceleration", [](P& p, py::handle q, py::handle qd, py::handle u) {
             return out(p.acceleration(read_vector<V>(q, "q", p.model().dof()), read_vector<V>(qd, "qd", p.model().dof()), read_vector<V>(u, "tau", p.model().dof())));
           }, py::arg("q"), py::arg("qd"), py::arg("tau"), "qdd under tau with friction, current parameter set.")
      .def("attach_payload", [](P& p, py::handle payload, double t_attach, double t_release) {
             try {
               p.attach_payload(read_vec<10>(payload, "payload"), t_attach, t_release);
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }, py::arg("payload"), py::arg("t_attach") = 0.0, py::arg("t_release") = INFINITY,
           "Attach 10 payload parameters (tip frame, about its origin) for t_attach <= t < t_release [s].")
      .def("set_unmodelled_friction", [](P& p, py::handle viscous, py::handle coulomb, double eps) {
             try {
               p.set_unmodelled_friction(read_vector<V>(viscous, "viscous", p.model().dof()),
                                         read_vector<V>(coulomb, "coulomb", p.model().dof()), eps);
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }, py::arg("viscous"), py::arg("coulomb"), py::arg("eps"),
           "Joint friction the URDF does not state: tau_f -= viscous qd + coulomb tanh(qd / eps).")
      .def("detach_payload", &P::detach_payload)
      .def_property_readonly("q", [](const P& p) { return out(p.q()); })
      .def_property_readonly("qd", [](const P& p) { return out(p.qd()); })
      .def_property_readonly("qdd", [](const P& p) { return out(p.qdd()); })
      .def_property_readonly("t", &P::t)
      .def_property_readonly("dt", [](const P& p) { return p.config().dt; })
      .def_property_readonly("payload_attached", &P::payload_attached)
      .def("parameters", [](const P& p) { return out(p.parameters()); }, "The 10N parameters in use now.");
}

template <int N>
py::object make(const ChainDescription& d) {
  return py::cast(std::make_unique<PyChain<N>>(d));
}

py::object serial_chain(const py::dict& d) {
  const ChainDescription c = description_from_dict(d);
  const int n = static_cast<int>(c.joints.size());
  if (n < 1 || n > kMaxJoints)
    throw py::value_error("description has " + std::to_string(n) + " moving joints; rac supports 1 to " +
                          std::to_string(kMaxJoints));
  try {
    return make<kDynamicJoints>(c);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
}

}  // namespace

void bind_chain(py::module_& m) {
  bind_n<kDynamicJoints>(m);  // one class for every joint count (bounded storage, no heap)
  m.attr("CHAIN_MAX_DOF") = kMaxJoints;
  m.attr("CHAIN_POSITION_LIMIT") = chain_status::kPositionLimit;
  m.attr("CHAIN_VELOCITY_LIMIT") = chain_status::kVelocityLimit;
  m.attr("CHAIN_EFFORT_LIMIT") = chain_status::kEffortLimit;
  m.def("serial_chain", &serial_chain, py::arg("description"),
        "A SerialChainN from a description dict (rac.urdf.ChainDescription.to_dict()); ValueError naming the "
        "field on bad input.");
}
