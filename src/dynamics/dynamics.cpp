// Eigen functors on the dual type must inline, or every scalar op becomes a call (5x slower).
#define EIGEN_STRONG_INLINE inline __attribute__((always_inline))
#include "mpm/dynamics/dynamics.hpp"

#include <cmath>

#include "dual.hpp"  // before kane.hpp: its value_of overloads must be visible there
#include "kane.hpp"
#include "mpm/io/error.hpp"

namespace mpm {
namespace {

using Elements = detail::MassElements<double>;

void build_or_throw(const Model& model, const Vector5& q, const Vector5& qd, Elements& E) {
  if (!q.allFinite() || !qd.allFinite()) throw InputError("dynamics", "non-finite joint position or velocity");
  if (!detail::build_mass_elements<double>(model, q.tail<3>(), qd, E))
    throw InputError("dynamics", "the Delta cannot be assembled at th = (" + std::to_string(q[2]) + ", " +
                                     std::to_string(q[3]) + ", " + std::to_string(q[4]) + ")");
}

}  // namespace

Vector5 friction_torque(const Model& model, const Vector5& qd) {
  const Friction& f = model.friction;
  Vector5 out;
  for (int i = 0; i < 5; ++i)  // (tanh skipped where there is no Coulomb friction: the default robot)
    out[i] = f.viscous[i] * qd[i] + (f.coulomb[i] != 0 ? f.coulomb[i] * std::tanh(qd[i] / f.coulomb_velocity) : 0.0);
  return out;
}

bool try_inverse_dynamics(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                          const Vector5& qdd) noexcept {
  if (!q.allFinite() || !qd.allFinite() || !qdd.allFinite()) return false;
  Elements E;
  if (!detail::build_mass_elements<double>(model, q.tail<3>(), qd, E)) return false;
  data.friction = friction_torque(model, qd);
  data.tau = detail::model_tau<double>(model, E, q.tail<3>(), qdd, model.gravity) + data.friction;
  return true;
}

const Vector5& inverse_dynamics(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                                const Vector5& qdd) {
  if (!try_inverse_dynamics(model, data, q, qd, qdd)) {  // say why
    Elements E;
    build_or_throw(model, q, qd, E);
    throw InputError("dynamics", "non-finite joint acceleration");
  }
  return data.tau;
}

void time_scaling_terms(const Model& model, const Vector5& q, const Vector5& qd, const Vector5& qdd, Vector5& rate,
                        Vector5& gravity) {
  Elements E;
  build_or_throw(model, q, qd, E);
  if (!qdd.allFinite()) throw InputError("dynamics", "non-finite joint acceleration");
  // tau is affine in gravity: the same mass elements give both parts.
  rate = detail::model_tau<double>(model, E, q.tail<3>(), qdd, 0.0);
  if (model.dynamics == DynamicsVariant::coupled)
    gravity = detail::coupled_gravity_tau(E, model.gravity);
  else
    gravity = detail::model_tau<double>(model, E, q.tail<3>(), qdd, model.gravity) - rate;
}

namespace {
// M for the coupled model directly; for the thesis variants (not symmetric) read it off tau,
// which is affine in qddot: M e_j = tau(e_j) - tau(0) at zero gravity (c0 = tau(0)).
void fill_mass_matrix(const Model& model, const Elements& E, const Vector3& th, const Vector5& c0, Matrix5& M) {
  if (model.dynamics == DynamicsVariant::coupled) {
    M = detail::coupled_mass_matrix(model, E);
    return;
  }
  for (int j = 0; j < 5; ++j) M.col(j) = detail::model_tau<double>(model, E, th, Vector5::Unit(j), 0.0) - c0;
}

// tau is affine in qddot and in gravity: read M, c and g off the same mass elements.
void terms_from_elements(const Model& model, const Elements& E, const Vector3& th, DynamicsData& data) {
  const Vector5 zero = Vector5::Zero();
  data.coriolis = detail::model_tau<double>(model, E, th, zero, 0.0);
  data.gravity = detail::model_tau<double>(model, E, th, zero, model.gravity) - data.coriolis;
  fill_mass_matrix(model, E, th, data.coriolis, data.M);
}
}  // namespace

void dynamics_terms(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd) {
  Elements E;
  build_or_throw(model, q, qd, E);
  terms_from_elements(model, E, q.tail<3>(), data);
  data.friction = friction_torque(model, qd);
}

const Matrix5& mass_matrix(const Model& model, DynamicsData& data, const Vector5& q) {
  Elements E;
  build_or_throw(model, q, Vector5::Zero(), E);
  const Vector3 th = q.tail<3>();
  const Vector5 c0 = model.dynamics == DynamicsVariant::coupled
                         ? Vector5::Zero()
                         : detail::model_tau<double>(model, E, th, Vector5::Zero(), 0.0);
  fill_mass_matrix(model, E, th, c0, data.M);
  return data.M;
}

const Vector5& forward_dynamics(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                                const Vector5& tau) {
  if (!tau.allFinite()) throw InputError("forward dynamics", "non-finite torque");
  dynamics_terms(model, data, q, qd);
  const Vector5 rhs = tau - data.coriolis - data.gravity - data.friction;
  if (model.dynamics == DynamicsVariant::coupled)
    data.qdd = data.M.llt().solve(rhs);
  else  // the thesis variants' M is not symmetric
    data.qdd = data.M.partialPivLu().solve(rhs);
  return data.qdd;
}

void inverse_dynamics_derivatives(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd,
                                  const Vector5& qdd) {
  // Forward mode in the three Delta angles only; the rates enter the velocity terms as a
  // quadratic form, whose Jacobian is assembled in closed form (model_velocity_jacobian). Dual<8>
  // over (th, qd) gave the same to round-off at twice the cost (6.9 against 3.6 us for the
  // angles alone; bench_dynamics).
  using AD = detail::Dual<3>;
  detail::Vec3<AD> th;
  detail::Vec5<AD> qd_ad;
  for (int i = 0; i < 3; ++i) th[i] = AD(q[2 + i], i);
  for (int j = 0; j < 5; ++j) qd_ad[j] = AD(qd[j]);
  if (!q.allFinite() || !qd.allFinite() || !qdd.allFinite())
    throw InputError("dynamics", "non-finite joint position, velocity or acceleration");
  detail::MassElements<AD> E;
  if (!detail::build_mass_elements<AD>(model, th, qd_ad, E))
    throw InputError("dynamics", "the Delta cannot be assembled");
  const detail::Vec5<AD> tau = detail::model_tau<AD>(model, E, th, qdd, model.gravity);
  data.friction = friction_torque(model, qd);
  data.dtau_ds.setZero();
  for (int r = 0; r < 5; ++r) {
    data.tau[r] = tau[r].v + data.friction[r];
    for (int k = 0; k < 3; ++k) data.dtau_ds(r, 5 + k) = tau[r].d[k];
  }
  data.dtau_dqd = detail::model_velocity_jacobian(model, E);
  const Friction& f = model.friction;
  for (int i = 0; i < 5; ++i) {
    const double t = std::tanh(qd[i] / f.coulomb_velocity);
    data.dtau_dqd(i, i) += f.viscous[i] + f.coulomb[i] * (1 - t * t) / f.coulomb_velocity;
  }
  if (model.dynamics == DynamicsVariant::coupled)
    data.M = detail::coupled_mass_matrix(model, E);
  else
    mass_matrix(model, data, q);
  data.dtau_dqdd = data.M;
}

Energy energy(const Model& model, DynamicsData& data, const Vector5& q, const Vector5& qd) {
  Elements E;
  build_or_throw(model, q, qd, E);
  data.M = detail::coupled_mass_matrix(model, E);
  Energy en;
  en.kinetic = 0.5 * qd.dot(data.M * qd);
  for (int k = 0; k < Elements::kPoints; ++k) en.potential += model.gravity * E.mass[k] * E.r[k].z();
  return en;
}

}  // namespace mpm
