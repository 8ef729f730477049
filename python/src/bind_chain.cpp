// Python bindings of the N-joint serial chain (rac/chain/*.hpp): SerialChain1 ...
// SerialChain7 (one class per compiled joint count) and serial_chain(description),
// which picks the class from the description's joint count. Thin: every equation lives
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
#include "rac/chain/chain.hpp"

namespace py = pybind11;
using namespace rac;

void bind_chain(py::module_& m);

namespace {

using F64 = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_str(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

F64 as_f64(py::handle obj, const std::string& name, const std::string& want) {
  F64 a;
  if (!obj.is_none()) {
    try {
      a = F64::ensure(obj);
    } catch (...) {
    }
  }
  if (!a) throw py::value_error(name + " must be a float array of shape " + want);
  return a;
}

template <typename M>
void check_finite(const M& v, const std::string& name) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v.data()[i]))
      throw py::value_error(name + " must be finite (entry " + std::to_string(i) + " is " +
                            std::to_string(v.data()[i]) + ")");
}

/// (R,) float array -> fixed-size vector; ValueError naming `name`.
template <int R>
Eigen::Matrix<double, R, 1> read_vec(py::handle obj, const std::string& name, bool finite = true) {
  const std::string want = "(" + std::to_string(R) + ",)";
  F64 a = as_f64(obj, name, want);
  if (a.ndim() != 1 || a.shape(0) != R) throw py::value_error(name + " must have shape " + want + " (got " + shape_str(a) + ")");
  Eigen::Matrix<double, R, 1> v;
  for (int i = 0; i < R; ++i) v[i] = a.data()[i];
  if (finite) check_finite(v, name);
  return v;
}

/// (4, 4) homogeneous transform -> Transform; ValueError naming `name`.
Transform read_transform(py::handle obj, const std::string& name) {
  F64 a = as_f64(obj, name, "(4, 4)");
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(name + " must have shape (4, 4) (got " + shape_str(a) + ")");
  const double* d = a.data();
  Transform T;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) T.R(i, j) = d[4 * i + j];
    T.p[i] = d[4 * i + 3];
  }
  if (!(d[12] == 0.0 && d[13] == 0.0 && d[14] == 0.0 && d[15] == 1.0))
    throw py::value_error(name + " must be homogeneous (last row 0 0 0 1)");
  check_finite(T.R, name);
  check_finite(T.p, name);
  return T;
}

py::array_t<double> transform_array(const Transform& T) {
  py::array_t<double> a({4, 4});
  double* d = a.mutable_data();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) d[4 * i + j] = T.R(i, j);
    d[4 * i + 3] = T.p[i];
  }
  d[12] = d[13] = d[14] = 0.0;
  d[15] = 1.0;
  return a;
}

using racpy::out;
using racpy::out_mat;

template <typename T>
T get_or(const py::dict& d, const char* key, const T& fallback, const std::string& where) {
  if (!d.contains(key)) return fallback;
  try {
    return py::cast<T>(d[key]);
  } catch (const py::cast_error&) {
    throw py::value_error(where + "." + key + " has the wrong type");
  }
}

double get_num(const py::dict& d, const char* key, double fallback, const std::string& where) {
  if (!d.contains(key)) return fallback;
  try {
    return py::cast<double>(d[key]);
  } catch (const py::cast_error&) {
    throw py::value_error(where + "." + key + " must be a number");
  }
}

/// A ChainDescription from the dict of rac.urdf.ChainDescription.to_dict() (the same
/// fields as rac/chain/description.hpp; transforms as 4x4 arrays, type "revolute" or
/// "prismatic"). Missing optional fields take the C++ defaults.
ChainDescription description_from_dict(const py::dict& d) {
  ChainDescription c;
  const std::string w = "description";
  c.name = get_or<std::string>(d, "name", "", w);
  c.base_link = get_or<std::string>(d, "base_link", "", w);
  c.tip_link = get_or<std::string>(d, "tip_link", "", w);
  if (d.contains("tip")) c.tip = read_transform(d["tip"], w + ".tip");
  if (d.contains("gravity")) c.gravity = read_vec<3>(d["gravity"], w + ".gravity");
  if (!d.contains("joints")) throw py::value_error(w + ".joints is missing");
  py::list joints;
  try {
    joints = py::list(d["joints"]);
  } catch (...) {
    throw py::value_error(w + ".joints must be a list of dicts");
  }
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string wj = w + ".joints[" + std::to_string(i) + "]";
    if (!py::isinstance<py::dict>(joints[i])) throw py::value_error(wj + " must be a dict");
    py::dict jd = joints[i].cast<py::dict>();
    JointDescription j;
    j.name = get_or<std::string>(jd, "name", "joint" + std::to_string(i + 1), wj);
    j.link = get_or<std::string>(jd, "link", "link" + std::to_string(i + 1), wj);
    const std::string type = get_or<std::string>(jd, "type", "revolute", wj);
    if (type == "revolute") {
      j.type = JointType::revolute;
    } else if (type == "prismatic") {
      j.type = JointType::prismatic;
    } else {
      throw py::value_error(wj + ".type must be 'revolute' or 'prismatic' (got '" + type + "')");
    }
    if (jd.contains("placement")) j.placement = read_transform(jd["placement"], wj + ".placement");
    if (jd.contains("axis")) j.axis = read_vec<3>(jd["axis"], wj + ".axis");
    if (!jd.contains("inertia")) throw py::value_error(wj + ".inertia (10 parameters) is missing");
    j.inertia = read_vec<10>(jd["inertia"], wj + ".inertia");
    j.lower = get_num(jd, "lower", j.lower, wj);
    j.upper = get_num(jd, "upper", j.upper, wj);
    j.velocity = get_num(jd, "velocity", j.velocity, wj);
    j.effort = get_num(jd, "effort", j.effort, wj);
    j.damping = get_num(jd, "damping", j.damping, wj);
    j.friction = get_num(jd, "friction", j.friction, wj);
    c.joints.push_back(j);
  }
  return c;
}

py::dict description_to_dict(const ChainDescription& c) {
  py::dict d;
  d["name"] = c.name;
  d["base_link"] = c.base_link;
  d["tip_link"] = c.tip_link;
  py::list joints;
  for (const auto& j : c.joints) {
    py::dict jd;
    jd["name"] = j.name;
    jd["link"] = j.link;
    jd["type"] = j.type == JointType::revolute ? "revolute" : "prismatic";
    jd["placement"] = transform_array(j.placement);
    jd["axis"] = out(j.axis);
    jd["inertia"] = out(j.inertia);
    jd["lower"] = j.lower;
    jd["upper"] = j.upper;
    jd["velocity"] = j.velocity;
    jd["effort"] = j.effort;
    jd["damping"] = j.damping;
    jd["friction"] = j.friction;
    joints.append(jd);
  }
  d["joints"] = joints;
  d["tip"] = transform_array(c.tip);
  d["gravity"] = out(c.gravity);
  return d;
}

/// A model and its workspace (one per Python object; calls hold the GIL).
template <int N>
struct PyChain {
  SerialChain<N> model;
  ChainData<N> data;
  explicit PyChain(const ChainDescription& d) : model(d) {}
  explicit PyChain(SerialChain<N> m) : model(std::move(m)) {}

  ChainParams<N> theta_or_model(py::handle theta) const {
    if (theta.is_none()) return model.parameters();
    return read_vec<10 * N>(theta, "theta");
  }
};

template <int N>
void bind_n(py::module_& m) {
  using C = PyChain<N>;
  using V = JointVec<N>;
  const std::string cls = "SerialChain" + std::to_string(N);
  const std::string doc = "The " + std::to_string(N) +
                          "-joint serial chain (rac/chain/model.hpp) and its workspace. Built by "
                          "serial_chain(description); rac.Arm is the documented interface.";
  auto q_ = [](py::handle o) { return read_vec<N>(o, "q"); };
  py::class_<C>(m, cls.c_str(), doc.c_str())
      .def_property_readonly("dof", [](const C&) { return N; })
      .def_property_readonly("name", [](const C& c) { return c.model.name(); })
      .def_property_readonly("joint_names", [](const C& c) { return c.model.joint_names(); })
      .def_property_readonly("link_names", [](const C& c) {
        std::vector<std::string> r;
        for (int i = 0; i < N; ++i) r.push_back(c.model.link_name(i));
        return r;
      })
      .def_property_readonly("joint_types", [](const C& c) {
        std::vector<std::string> r;
        for (int i = 0; i < N; ++i) r.push_back(c.model.is_revolute(i) ? "revolute" : "prismatic");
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
      .def("forward_kinematics", [q_](C& c, py::handle q) {
             forward_kinematics(c.model, c.data, q_(q));
             return transform_array(tip_pose(c.model, c.data));
           }, py::arg("q"), "Tip pose in the base frame (4, 4).")
      .def("link_poses", [q_](C& c, py::handle q) {
             forward_kinematics(c.model, c.data, q_(q));
             py::array_t<double> a({N, 4, 4});
             for (int i = 0; i < N; ++i) {
               py::array_t<double> T = transform_array(c.data.oMi[static_cast<std::size_t>(i)]);
               std::copy(T.data(), T.data() + 16, a.mutable_data() + 16 * i);
             }
             return a;
           }, py::arg("q"), "Poses of the joint frames F_1..F_N in the base frame (N, 4, 4).")
      .def("jacobian", [q_](C& c, py::handle q) {
             ChainJacobian<N> J;
             tip_jacobian(c.model, c.data, q_(q), J);
             return out_mat(J);
           }, py::arg("q"), "Tip Jacobian (6, N), rows [linear; angular], base-frame axes.")
      .def("bias_acceleration", [q_](C& c, py::handle q, py::handle qd) {
             return out(tip_bias_acceleration(c.model, c.data, q_(q), read_vec<N>(qd, "qd")));
           }, py::arg("q"), py::arg("qd"), "Jdot qd of the tip (6,), [linear; angular].")
      .def("rnea", [q_](C& c, py::handle q, py::handle qd, py::handle qdd, py::handle theta) {
             return out(rnea(c.model, c.data, c.theta_or_model(theta), q_(q), read_vec<N>(qd, "qd"),
                             read_vec<N>(qdd, "qdd")));
           }, py::arg("q"), py::arg("qd"), py::arg("qdd"), py::arg("theta") = py::none())
      .def("rnea_slotine_li", [q_](C& c, py::handle q, py::handle qd, py::handle v, py::handle a, py::handle theta) {
             return out(rnea_slotine_li(c.model, c.data, c.theta_or_model(theta), q_(q), read_vec<N>(qd, "qd"),
                                        read_vec<N>(v, "v"), read_vec<N>(a, "a")));
           }, py::arg("q"), py::arg("qd"), py::arg("v"), py::arg("a"), py::arg("theta") = py::none())
      .def("regressor_slotine_li", [q_](C& c, py::handle q, py::handle qd, py::handle v, py::handle a) {
             ChainRegressor<N> Y;
             regressor_slotine_li(c.model, c.data, q_(q), read_vec<N>(qd, "qd"), read_vec<N>(v, "v"),
                                  read_vec<N>(a, "a"), Y);
             return out_mat(Y);
           }, py::arg("q"), py::arg("qd"), py::arg("v"), py::arg("a"))
      .def("mass_matrix", [q_](C& c, py::handle q, py::handle theta) {
             JointMat<N> M;
             crba(c.model, c.data, c.theta_or_model(theta), q_(q), M);
             return out_mat(M);
           }, py::arg("q"), py::arg("theta") = py::none())
      .def("coriolis_matrix", [q_](C& c, py::handle q, py::handle qd, py::handle theta) {
             JointMat<N> Cm;
             coriolis_matrix(c.model, c.data, c.theta_or_model(theta), q_(q), read_vec<N>(qd, "qd"), Cm);
             return out_mat(Cm);
           }, py::arg("q"), py::arg("qd"), py::arg("theta") = py::none())
      .def("gravity_torque", [q_](C& c, py::handle q, py::handle theta) {
             return out(gravity_torque(c.model, c.data, c.theta_or_model(theta), q_(q)));
           }, py::arg("q"), py::arg("theta") = py::none())
      .def("aba", [q_](C& c, py::handle q, py::handle qd, py::handle tau, py::handle theta) {
             return out(aba(c.model, c.data, c.theta_or_model(theta), q_(q), read_vec<N>(qd, "qd"),
                            read_vec<N>(tau, "tau")));
           }, py::arg("q"), py::arg("qd"), py::arg("tau"), py::arg("theta") = py::none())
      .def("forward_dynamics_crba", [q_](C& c, py::handle q, py::handle qd, py::handle tau, py::handle theta) {
             return out(forward_dynamics_crba(c.model, c.data, c.theta_or_model(theta), q_(q),
                                              read_vec<N>(qd, "qd"), read_vec<N>(tau, "tau")));
           }, py::arg("q"), py::arg("qd"), py::arg("tau"), py::arg("theta") = py::none())
      .def("friction_torque", [](C& c, py::handle qd, double eps) {
             if (!(eps >= 0.0) || !std::isfinite(eps)) throw py::value_error("eps must be finite and >= 0");
             return out(friction_torque(c.model, read_vec<N>(qd, "qd"), eps));
           }, py::arg("qd"), py::arg("eps") = 0.0)
      .def("with_parameters", [](const C& c, py::handle theta) {
             return std::make_unique<C>(c.model.with_parameters(read_vec<10 * N>(theta, "theta")));
           }, py::arg("theta"))
      .def("with_payload", [](const C& c, py::handle p) {
             return std::make_unique<C>(c.model.with_payload(read_vec<10>(p, "payload")));
           }, py::arg("payload"), "A copy with 10 payload parameters (tip frame, about its origin) added to link N.")
      .def("payload_in_last_frame", [](const C& c, py::handle p) {
             return out(c.model.payload_in_last_frame(read_vec<10>(p, "payload")));
           }, py::arg("payload"))
      .def("scaled", [](const C& c, double s) { return std::make_unique<C>(c.model.scaled(s)); }, py::arg("s"))
      .def("check_state", [](const C& c, py::handle q, py::handle qd) {
             return check_state(c.model, read_vec<N>(q, "q", false), read_vec<N>(qd, "qd", false));
           }, py::arg("q"), py::arg("qd"),
           "Status word of (q, qd) (rac/chain/limits.hpp): non-finite fault, position/velocity limit bits.")
      .def("check_effort", [](const C& c, py::handle tau) {
             return check_effort(c.model, read_vec<N>(tau, "tau", false));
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
  const std::string pcls = "ChainPlant" + std::to_string(N);
  py::class_<P>(m, pcls.c_str(),
                "The simulated arm (rac/chain/plant.hpp): RK4 with substeps, joint friction, a payload switched "
                "in at a given time, limits reported in the status word (never clamped). Made by Arm.plant().")
      .def("reset", [](P& p, py::handle q, py::handle qd, double t) {
             p.reset(read_vec<N>(q, "q"), read_vec<N>(qd, "qd"), t);
           }, py::arg("q"), py::arg("qd"), py::arg("t") = 0.0, "Set the state q [rad or m], qd, time t [s].")
      .def("step", [](P& p, py::handle tau, py::handle tau_ext) {
             const V u = read_vec<N>(tau, "tau", false);
             return tau_ext.is_none() ? p.step(u) : p.step(u, read_vec<N>(tau_ext, "tau_ext", false));
           }, py::arg("tau"), py::arg("tau_ext") = py::none(),
           "One step of dt under the drive torque tau (+ an external joint torque); returns the status word "
           "(a non-finite torque: kFaultNonFinite, state untouched).")
      .def("acceleration", [](P& p, py::handle q, py::handle qd, py::handle u) {
             return out(p.acceleration(read_vec<N>(q, "q"), read_vec<N>(qd, "qd"), read_vec<N>(u, "tau")));
           }, py::arg("q"), py::arg("qd"), py::arg("tau"), "qdd under tau with friction, current parameter set.")
      .def("attach_payload", [](P& p, py::handle payload, double t_attach) {
             p.attach_payload(read_vec<10>(payload, "payload"), t_attach);
           }, py::arg("payload"), py::arg("t_attach") = 0.0,
           "Attach 10 payload parameters (tip frame, about its origin) from time t_attach [s] on.")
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
  switch (c.joints.size()) {
    case 1: return make<1>(c);
    case 2: return make<2>(c);
    case 3: return make<3>(c);
    case 4: return make<4>(c);
    case 5: return make<5>(c);
    case 6: return make<6>(c);
    case 7: return make<7>(c);
    default:
      throw py::value_error("description has " + std::to_string(c.joints.size()) +
                            " moving joints; the bindings are compiled for 1 to 7");
  }
}

}  // namespace

void bind_chain(py::module_& m) {
  bind_n<1>(m);
  bind_n<2>(m);
  bind_n<3>(m);
  bind_n<4>(m);
  bind_n<5>(m);
  bind_n<6>(m);
  bind_n<7>(m);
  m.attr("CHAIN_MAX_DOF") = 7;
  m.attr("CHAIN_POSITION_LIMIT") = chain_status::kPositionLimit;
  m.attr("CHAIN_VELOCITY_LIMIT") = chain_status::kVelocityLimit;
  m.attr("CHAIN_EFFORT_LIMIT") = chain_status::kEffortLimit;
  m.def("serial_chain", &serial_chain, py::arg("description"),
        "A SerialChainN from a description dict (rac.urdf.ChainDescription.to_dict()); ValueError naming the "
        "field on bad input.");
}
