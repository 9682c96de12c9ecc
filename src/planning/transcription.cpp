#include "mpm/planning/transcription.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>

#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/kinematics/redundancy.hpp"
#include "mpm/trajectory/cycloid.hpp"

namespace mpm::planning {
namespace {

using optim::MatrixXd;
using optim::VecRef;
using optim::VectorXd;

// ---------------------------------------------------------------------------------------------
// Quantities of one interval, each with its Jacobian wrt z = (x, u).
// ---------------------------------------------------------------------------------------------

/// A 5-vector limited to [lo, hi] in both directions: 10 inequality rows (y - hi)/s, (lo - y)/s.
enum class Block { q_knot, qd_knot, qdd_knot, tau_knot, tau_mid, q_mid, qd_mid };
const char* block_name(Block b) {
  switch (b) {
    case Block::q_knot: return "q";
    case Block::qd_knot: return "qd";
    case Block::qdd_knot: return "qdd";
    case Block::tau_knot: return "tau";
    case Block::tau_mid: return "tau (interval midpoint)";
    case Block::q_mid: return "q (interval midpoint)";
    case Block::qd_mid: return "qd (interval midpoint)";
  }
  return "?";
}

using BlockLimits = QuantityLimits;

BlockLimits limits_of(const Model& m, Block b) {
  const Limits& L = m.limits;
  switch (b) {
    case Block::q_knot:
    case Block::q_mid: return quantity_limits(m, LimitedQuantity::q);
    case Block::qd_knot:
    case Block::qd_mid: return quantity_limits(m, LimitedQuantity::qd);
    case Block::qdd_knot: return {-L.qdd_max, L.qdd_max, L.qdd_max};
    case Block::tau_knot:
    case Block::tau_mid: return quantity_limits(m, LimitedQuantity::tau);
  }
  throw std::logic_error("limits_of");
}

const char* quantity_name(LimitedQuantity which) {
  switch (which) {
    case LimitedQuantity::q: return "q";
    case LimitedQuantity::qd: return "qd";
    case LimitedQuantity::tau: return "tau";
  }
  return "?";
}

/// World-pose rows (goal, via-points) are divided by these scales: 1 cm for x, y, z, 1 rad for phi.
/// In metres the residuals are so small that a weak initial penalty lets a time-weighted cost
/// shrink the motion and miss the goal; in centimetres they weigh like the joint rows.
const Vector4 kPoseRowScale(0.01, 0.01, 0.01, 1.0);

/// World pose of P and its Jacobian wrt (x_m, y_m, phi_m, th1, th2, th3).
bool world_pose_and_jacobian(const Model& model, Data& kin, const Eigen::Vector3d& base_xyphi, const Vector3& theta,
                             Vector4& pose, Eigen::Matrix<double, 4, 6>* J) {
  if (delta_forward_kinematics(model, kin, theta) != FkFailure::none) return false;
  const BasePose base{base_xyphi[0], base_xyphi[1], base_xyphi[2]};
  pose = world_pose(model, base, kin.platform);
  if (J) {
    delta_jacobians(model, kin);
    const double c = std::cos(base.phi), s = std::sin(base.phi), lb = model.geometry.l_b;
    const Vector3& p = kin.platform;
    J->setZero();
    (*J)(0, 0) = 1;
    (*J)(1, 1) = 1;
    (*J)(0, 2) = lb * s - s * p.x() - c * p.y();
    (*J)(1, 2) = -lb * c + c * p.x() - s * p.y();
    (*J)(3, 2) = 1;
    const Matrix3 R = rotation_z(base.phi);
    J->block<3, 3>(0, 3) = R * kin.Jp;
  }
  return true;
}

/// The acceleration at the start of interval k and the jerk over it, as each discretisation
/// defines them from the knot acceleration (piecewise-linear), the control v and, for
/// Adams–Bashforth, the previous interval's v.
struct IntervalInputs {
  Vector5 acc0, jerk;
};
IntervalInputs interval_inputs(Discretisation disc, int k, const Vector5& knot_qdd, const Vector5& v,
                               const Vector5& v_prev) {
  switch (disc) {
    case Discretisation::piecewise_linear: return {knot_qdd, v};
    case Discretisation::piecewise_constant: return {v, Vector5::Zero()};
    case Discretisation::adams_bashforth: return {k > 0 ? Vector5(1.5 * v - 0.5 * v_prev) : v, Vector5::Zero()};
  }
  throw std::logic_error("interval_inputs");
}

// ---------------------------------------------------------------------------------------------
// Stage data and model
// ---------------------------------------------------------------------------------------------

struct MpmStageData : optim::StageData {
  MpmStageData(const Model& model, int nx, int nu, int nc, size_t refinement_tau_points)
      : StageData(nx, nu, nc),
        dyn_k(model),
        dyn_m(model),
        kin(model),
        Jz(5, nx + nu),
        Jtau_k(5, nx + nu),
        Jtau_m(5, nx + nu),
        Jq_m(5, nx + nu),
        Jqd_m(5, nx + nu),
        Ja_m(5, nx + nu),
        Dacc(5, nx + nu),
        Dj(5, nx + nu),
        Jr(11, nx + nu),
        r(11),
        Fz(nx, nx + nu),
        dyn_x(refinement_tau_points, DynamicsData(model)),
        Jtau_x(refinement_tau_points, MatrixXd(5, nx + nu)),
        Jq_x(5, nx + nu),
        Jqd_x(5, nx + nu),
        Ja_x(5, nx + nu) {}
  DynamicsData dyn_k, dyn_m;  // at the knot and at the interval midpoint
  Data kin;
  // physical values at the knot and the interval midpoint
  double h = 0;
  Vector5 v, q, qd, a, q_m, qd_m, a_m, tau_k, tau_m;
  Vector5 acc0, jerk;  // at the interval start, and over the interval
  MatrixXd Jz;         // scratch
  MatrixXd Jtau_k, Jtau_m, Jq_m, Jqd_m, Ja_m;
  MatrixXd Dacc, Dj;  // acceleration at the interval start and jerk, d/dz
  MatrixXd Jr;        // cost residual Jacobian
  VectorXd r;         // cost residual: l = |r|^2 + w_t h
  MatrixXd Fz;        // [Fx Fu]
  // The dense refinement's rows: dynamics and torque Jacobians at their distinct torque points,
  // and scratch for the state's Jacobians at a point.
  std::vector<DynamicsData> dyn_x;
  std::vector<MatrixXd> Jtau_x;
  MatrixXd Jq_x, Jqd_x, Ja_x;
};

class MpmStage final : public optim::StageModel {
 public:
  MpmStage(const Transcription& tr, int k, int n_eq, int n_in, std::vector<Block> blocks, const ViaPoint* via,
           std::vector<RefinementRow> refinement)
      : StageModel(tr.layout.nx, 6, n_eq, n_in + static_cast<int>(refinement.size())),
        model_(tr.model),
        weights_(tr.task.weights),
        disc_(tr.task.discretisation),
        L_(tr.layout),
        hs_(tr.h_scale),
        vs_(tr.v_scale),
        k_(k),
        blocks_(std::move(blocks)),
        via_(via ? std::optional<ViaPoint>(*via) : std::nullopt),
        manip_min_(tr.task.manipulability_min),
        refinement_(std::move(refinement)) {
    for (const RefinementRow& r : refinement_) {
      int point = -1;
      if (r.which == LimitedQuantity::tau) {
        const auto it = std::find(tau_points_.begin(), tau_points_.end(), r.at);
        point = static_cast<int>(it - tau_points_.begin());
        if (it == tau_points_.end()) tau_points_.push_back(r.at);
      }
      tau_point_of_.push_back(point);
      // The row's bound and scale, fixed for the stage (not recomputed in every evaluation).
      const QuantityLimits lim = quantity_limits(model_, r.which);
      refinement_bound_.push_back(r.upper ? lim.hi[r.joint] - r.margin : lim.lo[r.joint] + r.margin);
      refinement_scale_.push_back(lim.scale[r.joint]);
    }
    u_lower[0] = model_.limits.h_min / hs_;
    u_upper[0] = model_.limits.h_max / hs_;
    u_lower.tail<5>().setConstant(-1);
    u_upper.tail<5>().setConstant(1);
    U_sqrt_ = weights_.U.cwiseSqrt();
    Q_sqrt_ = weights_.Q.cwiseSqrt();
  }

  std::unique_ptr<optim::StageData> create_data() const override {
    return std::make_unique<MpmStageData>(model_, nx(), nu(), nc(), tau_points_.size());
  }

  void calc(optim::StageData& base_data, const VecRef& x, const VecRef& u) const override {
    auto& d = static_cast<MpmStageData&>(base_data);
    // A trial point where the Delta cannot be assembled gets a NaN cost, without an exception
    // (which would allocate inside the line search).
    if (!evaluate(d, x, u, false)) d.cost = std::numeric_limits<double>::quiet_NaN();
  }

  void calc_diff(optim::StageData& base_data, const VecRef& x, const VecRef& u) const override {
    auto& d = static_cast<MpmStageData&>(base_data);
    evaluate(d, x, u, true);
  }

  // The joint transition is polynomial in h and linear in everything else, so its second
  // derivatives are the h-rows: d^2 f / dh dz and d^2 f / dh^2. The base pose's second
  // derivatives are left out (Gauss–Newton there; its co-state is zero without world goals).
  // Stop 19 added them exactly (checked against finite differences): world goals then failed
  // more often (docs/planning.md, known gaps), so they stay out.
  void add_transition_hessian(optim::StageData& base_data, const VecRef&, const VecRef&, const VecRef& lambda,
                              MatrixXd& H) const override {
    auto& d = static_cast<MpmStageData&>(base_data);
    const int nx = this->nx(), iu = nx, iq = L_.q, iqd = L_.qd;
    const double h = d.h;
    const bool pl = disc_ == Discretisation::piecewise_linear;
    const bool ab = disc_ == Discretisation::adams_bashforth && k_ > 0;
    const Vector5 lq = lambda.segment<5>(iq), lqd = lambda.segment<5>(iqd);
    const Vector5& acc0 = d.acc0;
    const Vector5& j = d.jerk;
    // row = d/dz of lambda . (d f / d h), per unit of h; then scaled by hs.
    auto row = d.Jr.row(0);  // scratch (Jr is not needed after calc_diff)
    row.setZero();
    if (disc_ == Discretisation::adams_bashforth) {
      // q+ = q + h (1.5 qd - 0.5 qd_prev) (Euler on the first step), qd+ = qd + h acc0
      if (ab) {
        row.segment(iqd, 5) += 1.5 * lq.transpose();
        row.segment(L_.qd_prev, 5) -= 0.5 * lq.transpose();
      } else {
        row.segment(iqd, 5) += lq.transpose();
      }
      row.noalias() += lqd.transpose() * d.Dacc;  // (both updates are linear in h: no h-h term)
    } else {
      // q+ = q + h qd + h^2/2 acc0 + h^3/6 j,  qd+ = qd + h acc0 + h^2/2 j,  a+ = a + h j
      row.segment(iqd, 5) += lq.transpose();
      row.noalias() += lq.transpose() * (h * d.Dacc + 0.5 * h * h * d.Dj);
      row.noalias() += lqd.transpose() * (d.Dacc + h * d.Dj);
      if (pl) row.noalias() += lambda.segment<5>(L_.qdd).transpose() * d.Dj;
      H(iu, iu) += hs_ * hs_ * (lq.dot(acc0 + h * j) + lqd.dot(j));
    }
    row *= hs_;
    row[iu] = 0;  // the h-h term is added above
    H.row(iu) += row;
    H.col(iu) += row.transpose();
  }

  std::string constraint_name(int row) const override {
    const std::string at = " at knot " + std::to_string(k_);
    if (row < n_eq()) {
      if (!via_) return "equality " + std::to_string(row) + at;
      static const char* axes[] = {"x", "y", "z", "phi"};
      const int n_geo = via_kind_rows();
      if (row < n_geo) {
        if (via_->kind == ViaPoint::Kind::joints) return std::string("via-point ") + kJointNames[row] + at;
        return std::string("via-point ") + axes[row] + at;
      }
      return "via-point time" + at;
    }
    const int i = row - n_eq();
    const int extra = static_cast<int>(blocks_.size()) * 10;
    const int n_manip = manip_min_ > 0 ? 1 : 0;
    if (i >= extra + n_manip) {
      const RefinementRow& r = refinement_[i - extra - n_manip];
      char frac[32];
      std::snprintf(frac, sizeof frac, "%.3f", r.at);
      return std::string(quantity_name(r.which)) + " " + kJointNames[r.joint] + (r.upper ? " <= " : " >= ") +
             (r.which == LimitedQuantity::qd ? (r.upper ? "qd_max" : "-qd_max")
                                             : std::string(quantity_name(r.which)) + (r.upper ? "_max" : "_min")) +
             " at " + frac + " of the interval after knot " + std::to_string(k_) + " (dense refinement)";
    }
    if (i >= extra) return "manipulability >= manipulability_min" + at;
    const Block b = blocks_[i / 10];
    const int j = (i % 10) % 5;
    const bool upper = (i % 10) < 5;
    std::string lim;
    switch (b) {
      case Block::q_knot:
      case Block::q_mid: lim = upper ? "q_max" : "q_min"; break;
      case Block::qd_knot:
      case Block::qd_mid: lim = upper ? "qd_max" : "-qd_max"; break;
      case Block::qdd_knot: lim = upper ? "qdd_max" : "-qdd_max"; break;
      case Block::tau_knot:
      case Block::tau_mid: lim = upper ? "tau_max" : "tau_min"; break;
    }
    return std::string(block_name(b)) + " " + kJointNames[j] + (upper ? " <= " : " >= ") + lim + at;
  }

 private:
  int via_kind_rows() const {
    if (!via_) return 0;
    switch (via_->kind) {
      case ViaPoint::Kind::joints: return 5;
      case ViaPoint::Kind::position: return 3;
      case ViaPoint::Kind::pose: return 4;
    }
    return 0;
  }

  // Everything of the stage in one place; `diff` adds the derivatives. Without `diff`, false
  // means the point is outside the model's domain (nothing thrown); with `diff` that throws.
  bool evaluate(MpmStageData& d, const VecRef& x, const VecRef& u, bool diff) const {
    const int nx = this->nx();
    const int iq = L_.q, iqd = L_.qd;
    d.h = hs_ * u[0];
    d.v = vs_.cwiseProduct(u.tail<5>());
    const double h = d.h;
    // The solver may try periods outside [h_min, h_max] (its bounds are penalties); far below
    // h_min the square roots of the cost degenerate, so such a trial point is rejected.
    if (!(h >= 0.5 * model_.limits.h_min)) {
      d.cost = std::numeric_limits<double>::quiet_NaN();
      if (diff) throw std::domain_error("sampling period below h_min / 2");
      return false;
    }
    d.q = x.segment<5>(iq);
    d.qd = x.segment<5>(iqd);
    const bool pl = disc_ == Discretisation::piecewise_linear;
    const bool ab = disc_ == Discretisation::adams_bashforth && k_ > 0;
    // The acceleration at the knot, and at the interval start and the jerk over it.
    d.a = pl ? Vector5(x.segment<5>(L_.qdd)) : d.v;
    const IntervalInputs in =
        interval_inputs(disc_, k_, d.a, d.v, L_.v_prev >= 0 ? Vector5(x.segment<5>(L_.v_prev)) : Vector5::Zero());
    d.acc0 = in.acc0;
    d.jerk = in.jerk;
    const Vector5& acc0 = d.acc0;
    const Vector5& j = d.jerk;

    // --- transition --------------------------------------------------------------------
    d.x_next = x;
    if (L_.t >= 0) d.x_next[L_.t] = x[L_.t] + h;
    if (ab) {
      const Vector5 qd_prev = x.segment<5>(L_.qd_prev);
      d.x_next.segment<5>(iq) = d.q + h * (1.5 * d.qd - 0.5 * qd_prev);
    } else if (disc_ == Discretisation::adams_bashforth) {
      d.x_next.segment<5>(iq) = d.q + h * d.qd;  // first step: Euler (no previous rate yet)
    } else {
      d.x_next.segment<5>(iq) = d.q + h * d.qd + 0.5 * h * h * acc0 + h * h * h / 6.0 * j;
    }
    d.x_next.segment<5>(iqd) = d.qd + h * acc0 + 0.5 * h * h * j;
    if (pl) d.x_next.segment<5>(L_.qdd) = d.a + h * j;
    if (disc_ == Discretisation::adams_bashforth) {
      d.x_next.segment<5>(L_.qd_prev) = d.qd;
      d.x_next.segment<5>(L_.v_prev) = d.v;
    }
    Eigen::Matrix<double, 3, 8> Jb;
    if (L_.base >= 0) {
      const BasePose b0{x[L_.base], x[L_.base + 1], x[L_.base + 2]};
      const BasePose b1 =
          integrate_base_polynomial(model_, b0, d.qd.head<2>(), acc0.head<2>(), j.head<2>(), h, diff ? &Jb : nullptr);
      d.x_next[L_.base] = b1.x;
      d.x_next[L_.base + 1] = b1.y;
      d.x_next[L_.base + 2] = b1.phi;
    }

    // --- midpoint state (the constant-jerk / constant-acceleration model of the interval) ---
    interval_point(d, 0.5, &d.q_m, &d.qd_m, &d.a_m);

    // --- torques at the knot and the midpoint ------------------------------------------
    if (diff) {
      inverse_dynamics_derivatives(model_, d.dyn_k, d.q, d.qd, d.a);
      inverse_dynamics_derivatives(model_, d.dyn_m, d.q_m, d.qd_m, d.a_m);
      d.tau_k = d.dyn_k.tau;
      d.tau_m = d.dyn_m.tau;
    } else {
      if (!try_inverse_dynamics(model_, d.dyn_k, d.q, d.qd, d.a) ||
          !try_inverse_dynamics(model_, d.dyn_m, d.q_m, d.qd_m, d.a_m))
        return false;
      d.tau_k = d.dyn_k.tau;
      d.tau_m = d.dyn_m.tau;
    }

    // --- cost: h [tau^T U tau + w_t + qd^T Q qd + delta omega] ----------------------------
    const double sh = std::sqrt(h);
    d.r.head<5>() = sh * U_sqrt_.cwiseProduct(d.tau_k);
    d.r.segment<5>(5) = sh * Q_sqrt_.cwiseProduct(d.qd);
    double omega = 0;
    Vector3 domega = Vector3::Zero();
    if (weights_.delta > 0 && !singularity_measure(d, diff, omega, domega)) return false;
    d.r[10] = std::sqrt(h * weights_.delta * omega);
    d.cost = d.r.squaredNorm() + weights_.w_t * h;

    // --- constraints ---------------------------------------------------------------------
    int row = 0;
    Eigen::Vector4d pose_k = Eigen::Vector4d::Zero();
    Eigen::Matrix<double, 4, 6> Jpose;
    if (via_) {
      if (via_->kind == ViaPoint::Kind::joints) {
        d.c.head<5>() = d.q - via_->q;
      } else {
        if (!world_pose_and_jacobian(model_, d.kin, x.segment<3>(L_.base), d.q.tail<3>(), pose_k,
                                     diff ? &Jpose : nullptr)) {
          if (!diff) return false;
          throw InputError("via-point", "the Delta cannot be assembled");
        }
        const int n = via_kind_rows();
        d.c.head(n) = (pose_k.head(n) - via_->pose.head(n)).cwiseQuotient(kPoseRowScale.head(n));
      }
      row = via_kind_rows();
      if (via_->timed()) d.c[row++] = x[L_.t] - via_->time;
    }
    for (const Block b : blocks_) {
      const Vector5& y = block_value(d, b);
      const BlockLimits lim = limits_of(model_, b);
      d.c.segment<5>(row) = (y - lim.hi).cwiseQuotient(lim.scale);
      d.c.segment<5>(row + 5) = (lim.lo - y).cwiseQuotient(lim.scale);
      row += 10;
    }
    double manip = 0;
    Vector5 dmanip = Vector5::Zero();
    if (manip_min_ > 0) {
      if (!manipulability_at(d, x, diff, manip, dmanip)) return false;
      d.c[row++] = (manip_min_ - manip) / manip_min_;
    }
    if (!refinement_.empty()) {
      for (size_t p = 0; p < tau_points_.size(); ++p) {
        Vector5 qs, qds, as;
        interval_point(d, tau_points_[p], &qs, &qds, &as);
        if (diff) {
          inverse_dynamics_derivatives(model_, d.dyn_x[p], qs, qds, as);
        } else if (!try_inverse_dynamics(model_, d.dyn_x[p], qs, qds, as)) {
          return false;
        }
      }
      for (size_t i = 0; i < refinement_.size(); ++i) {
        const RefinementRow& r = refinement_[i];
        double y = 0;
        if (r.which == LimitedQuantity::tau) {
          y = d.dyn_x[tau_point_of_[i]].tau[r.joint];
        } else {
          Vector5 qs, qds;
          interval_point(d, r.at, &qs, &qds, nullptr);
          y = (r.which == LimitedQuantity::q ? qs : qds)[r.joint];
        }
        const double bound = refinement_bound_[i];
        d.c[row++] = (r.upper ? y - bound : bound - y) / refinement_scale_[i];
      }
    }
    if (!diff) return true;

    // ===================== derivatives ====================================================
    // acc0 (acceleration at the interval start) and j (jerk) as linear maps of z.
    MatrixXd& Dacc = d.Dacc;
    MatrixXd& Dj = d.Dj;
    Dacc.setZero();
    Dj.setZero();
    const int iu = nx;  // column of u[0] in z
    if (pl) {
      Dacc.block(0, L_.qdd, 5, 5).setIdentity();
      Dj.block(0, iu + 1, 5, 5) = vs_.asDiagonal();
    } else {
      Dacc.block(0, iu + 1, 5, 5) = ((ab ? 1.5 : 1.0) * vs_).asDiagonal();
      if (ab) Dacc.block(0, L_.v_prev, 5, 5).diagonal().setConstant(-0.5);
    }
    // Transition Jacobian Fz = d x_next / d z.
    MatrixXd& F = d.Fz;
    F.setZero();
    F.leftCols(nx).setIdentity();
    if (L_.t >= 0) F(L_.t, iu) = hs_;
    if (ab) {
      F.block(iq, iqd, 5, 5).diagonal().setConstant(1.5 * h);
      F.block(iq, L_.qd_prev, 5, 5).diagonal().setConstant(-0.5 * h);
      F.block(iq, iu, 5, 1) = hs_ * (1.5 * d.qd - 0.5 * x.segment<5>(L_.qd_prev));
    } else if (disc_ == Discretisation::adams_bashforth) {
      F.block(iq, iqd, 5, 5).diagonal().setConstant(h);
      F.block(iq, iu, 5, 1) = hs_ * d.qd;
    } else {
      F.block(iq, iqd, 5, 5).diagonal().setConstant(h);
      F.middleRows(iq, 5) += 0.5 * h * h * Dacc + h * h * h / 6.0 * Dj;
      F.block(iq, iu, 5, 1) = hs_ * (d.qd + h * acc0 + 0.5 * h * h * j);
    }
    F.middleRows(iqd, 5) += h * Dacc + 0.5 * h * h * Dj;
    F.block(iqd, iu, 5, 1) = hs_ * (acc0 + h * j);
    if (pl) {
      F.middleRows(L_.qdd, 5) += h * Dj;
      F.block(L_.qdd, iu, 5, 1) = hs_ * j;
    }
    if (disc_ == Discretisation::adams_bashforth) {
      F.middleRows(L_.qd_prev, 5).setZero();
      F.block(L_.qd_prev, iqd, 5, 5).setIdentity();
      F.middleRows(L_.v_prev, 5).setZero();
      F.block(L_.v_prev, iu + 1, 5, 5) = vs_.asDiagonal();
    }
    if (L_.base >= 0) {  // base: inputs (phi0, qd_wheels, acc0_wheels, j_wheels, h)
      const int ib = L_.base;
      F.block(ib, ib + 2, 3, 1) = Jb.col(0);
      F.block(ib, iqd, 3, 2) += Jb.middleCols<2>(1);
      F.middleRows(ib, 3).noalias() += Jb.middleCols<2>(3) * Dacc.topRows(2);
      F.middleRows(ib, 3).noalias() += Jb.middleCols<2>(5) * Dj.topRows(2);
      F.block(ib, iu, 3, 1) += hs_ * Jb.col(7);
    }
    d.Fx = F.leftCols(nx);
    d.Fu = F.rightCols(6);

    // Torque Jacobians at the knot and the midpoint.
    {
      const auto Tth = d.dyn_k.dtau_ds.rightCols<3>();
      d.Jtau_k.setZero();
      d.Jtau_k.middleCols(iq + 2, 3) = Tth;
      d.Jtau_k.middleCols(iqd, 5) = d.dyn_k.dtau_dqd;
      if (pl)
        d.Jtau_k.middleCols(L_.qdd, 5) = d.dyn_k.dtau_dqdd;
      else
        d.Jtau_k.middleCols(iu + 1, 5) = d.dyn_k.dtau_dqdd * vs_.asDiagonal();
      interval_point_jacobians(d, 0.5, &d.Jq_m, &d.Jqd_m, &d.Ja_m);
      d.Jtau_m.noalias() = d.dyn_m.dtau_ds.rightCols<3>() * d.Jq_m.middleRows(2, 3);
      d.Jtau_m.noalias() += d.dyn_m.dtau_dqd * d.Jqd_m;
      d.Jtau_m.noalias() += d.dyn_m.dtau_dqdd * d.Ja_m;
    }

    // Cost residual Jacobian; l = |r|^2 + w_t h, Gauss–Newton Hessian 2 Jr^T Jr.
    MatrixXd& Jr = d.Jr;
    Jr.setZero();
    const double dsh = hs_ / (2 * sh);  // d sqrt(h) / d u0
    Jr.topRows<5>() = sh * U_sqrt_.asDiagonal() * d.Jtau_k;
    Jr.block(0, iu, 5, 1) += dsh * U_sqrt_.cwiseProduct(d.tau_k);
    Jr.block(5, iqd, 5, 5) = (sh * Q_sqrt_).asDiagonal();
    Jr.block(5, iu, 5, 1) = dsh * Q_sqrt_.cwiseProduct(d.qd);
    if (weights_.delta > 0 && d.r[10] > 0) {
      const double coef = weights_.delta / (2 * d.r[10]);
      for (int i = 0; i < 3; ++i) Jr(10, iq + 2 + i) = coef * h * domega[i];
      Jr(10, iu) = coef * omega * hs_;
    }
    d.lx.noalias() = 2.0 * Jr.leftCols(nx).transpose() * d.r;
    d.lu.noalias() = 2.0 * Jr.rightCols(6).transpose() * d.r;
    d.lu[0] += weights_.w_t * hs_;
    d.lxx.noalias() = 2.0 * Jr.leftCols(nx).transpose() * Jr.leftCols(nx);
    d.lxu.noalias() = 2.0 * Jr.leftCols(nx).transpose() * Jr.rightCols(6);
    d.luu.noalias() = 2.0 * Jr.rightCols(6).transpose() * Jr.rightCols(6);

    // Constraint Jacobians.
    d.Cx.setZero();
    d.Cu.setZero();
    row = 0;
    if (via_) {
      if (via_->kind == ViaPoint::Kind::joints) {
        d.Cx.block(0, iq, 5, 5).setIdentity();
      } else {
        const int n = via_kind_rows();
        d.Cx.block(0, L_.base, n, 3) = kPoseRowScale.head(n).cwiseInverse().asDiagonal() * Jpose.block(0, 0, n, 3);
        d.Cx.block(0, iq + 2, n, 3) = kPoseRowScale.head(n).cwiseInverse().asDiagonal() * Jpose.block(0, 3, n, 3);
      }
      row = via_kind_rows();
      if (via_->timed()) d.Cx(row++, L_.t) = 1;
    }
    for (const Block b : blocks_) {
      block_jacobian(d, b);
      const Vector5 inv = limits_of(model_, b).scale.cwiseInverse();
      d.Cx.block(row, 0, 5, nx) = inv.asDiagonal() * d.Jz.leftCols(nx);
      d.Cu.block(row, 0, 5, 6) = inv.asDiagonal() * d.Jz.rightCols(6);
      d.Cx.block(row + 5, 0, 5, nx) = -d.Cx.block(row, 0, 5, nx);
      d.Cu.block(row + 5, 0, 5, 6) = -d.Cu.block(row, 0, 5, 6);
      row += 10;
    }
    if (manip_min_ > 0) {
      for (int i = 0; i < 5; ++i) d.Cx(row, iq + i) = -dmanip[i] / manip_min_;
      ++row;
    }
    if (!refinement_.empty()) {
      for (size_t p = 0; p < tau_points_.size(); ++p) {
        interval_point_jacobians(d, tau_points_[p], &d.Jq_x, &d.Jqd_x, &d.Ja_x);
        const DynamicsData& dp = d.dyn_x[p];
        d.Jtau_x[p].noalias() = dp.dtau_ds.rightCols<3>() * d.Jq_x.middleRows(2, 3);
        d.Jtau_x[p].noalias() += dp.dtau_dqd * d.Jqd_x;
        d.Jtau_x[p].noalias() += dp.dtau_dqdd * d.Ja_x;
      }
      for (size_t i = 0; i < refinement_.size(); ++i, ++row) {
        const RefinementRow& r = refinement_[i];
        const MatrixXd* J = nullptr;
        if (r.which == LimitedQuantity::tau) {
          J = &d.Jtau_x[tau_point_of_[i]];
        } else if (r.which == LimitedQuantity::q) {
          interval_point_jacobians(d, r.at, &d.Jq_x, nullptr, nullptr);
          J = &d.Jq_x;
        } else {
          interval_point_jacobians(d, r.at, nullptr, &d.Jqd_x, nullptr);
          J = &d.Jqd_x;
        }
        const double sign = (r.upper ? 1.0 : -1.0) / refinement_scale_[i];
        d.Cx.row(row) = sign * J->row(r.joint).leftCols(nx);
        d.Cu.row(row) = sign * J->row(r.joint).rightCols(6);
      }
    }
    return true;
  }

  // The interval's state at fraction s of it (the constant-jerk / constant-acceleration model):
  // q_s = q + hs qd + hs^2/2 acc0 + hs^3/6 j, qd_s = qd + hs acc0 + hs^2/2 j, a_s = acc0 + hs j.
  void interval_point(const MpmStageData& d, double s, Vector5* q, Vector5* qd, Vector5* a) const {
    const double hs = s * d.h;
    if (q) *q = d.q + hs * d.qd + 0.5 * hs * hs * d.acc0 + hs * hs * hs / 6.0 * d.jerk;
    if (qd) *qd = d.qd + hs * d.acc0 + 0.5 * hs * hs * d.jerk;
    if (a) *a = d.acc0 + hs * d.jerk;
  }

  // Their Jacobians wrt z (once Dacc and Dj are set), with d hs / d u0 = s hs_.
  void interval_point_jacobians(MpmStageData& d, double s, MatrixXd* Jq, MatrixXd* Jqd, MatrixXd* Ja) const {
    const int iq = L_.q, iqd = L_.qd, iu = nx();
    const double hs = s * d.h, dhs = s * hs_;
    const Vector5& acc0 = d.acc0;
    const Vector5& j = d.jerk;
    if (Jq) {
      *Jq = 0.5 * hs * hs * d.Dacc + hs * hs * hs / 6.0 * d.Dj;
      Jq->block(0, iq, 5, 5).diagonal().array() += 1.0;
      Jq->block(0, iqd, 5, 5).diagonal().array() += hs;
      Jq->col(iu) = dhs * (d.qd + hs * acc0 + 0.5 * hs * hs * j);
    }
    if (Jqd) {
      *Jqd = hs * d.Dacc + 0.5 * hs * hs * d.Dj;
      Jqd->block(0, iqd, 5, 5).diagonal().array() += 1.0;
      Jqd->col(iu) = dhs * (acc0 + hs * j);
    }
    if (Ja) {
      *Ja = d.Dacc + hs * d.Dj;
      Ja->col(iu) = dhs * j;
    }
  }

  const Vector5& block_value(const MpmStageData& d, Block b) const {
    switch (b) {
      case Block::q_knot: return d.q;
      case Block::qd_knot: return d.qd;
      case Block::qdd_knot: return d.a;
      case Block::tau_knot: return d.tau_k;
      case Block::tau_mid: return d.tau_m;
      case Block::q_mid: return d.q_m;
      case Block::qd_mid: return d.qd_m;
    }
    throw std::logic_error("block_value");
  }

  void block_jacobian(MpmStageData& d, Block b) const {
    d.Jz.setZero();
    switch (b) {
      case Block::q_knot: d.Jz.block(0, L_.q, 5, 5).setIdentity(); break;
      case Block::qd_knot: d.Jz.block(0, L_.qd, 5, 5).setIdentity(); break;
      case Block::qdd_knot: d.Jz.block(0, L_.qdd, 5, 5).setIdentity(); break;
      case Block::tau_knot: d.Jz = d.Jtau_k; break;
      case Block::tau_mid: d.Jz = d.Jtau_m; break;
      case Block::q_mid: d.Jz = d.Jq_m; break;
      case Block::qd_mid: d.Jz = d.Jqd_m; break;
    }
  }

  // omega = |Jp|_F |Jp^-1|_F / 3 (>= 1, infinite at both singularity types) and d omega / d th.
  // False (without diff) or InputError (with it) where the Delta cannot be assembled.
  bool singularity_measure(MpmStageData& d, bool diff, double& omega, Vector3& domega) const {
    const Vector3 th = d.q.tail<3>();
    if (delta_forward_kinematics(model_, d.kin, th) != FkFailure::none) {
      if (!diff) return false;
      throw InputError("singularity measure", "the Delta cannot be assembled");
    }
    delta_jacobians(model_, d.kin);
    const Matrix3 Jp = d.kin.Jp;
    const Matrix3 Jinv = d.kin.B.cwiseInverse().asDiagonal() * d.kin.A;  // (A^-1 B)^-1 = B^-1 A
    const double n1 = Jp.norm(), n2 = Jinv.norm();
    omega = n1 * n2 / 3.0;
    if (!diff) return true;
    const BasePose base{0, 0, 0};
    const Vector5 qfull = d.q;
    jacobian(model_, d.kin, base, qfull);
    jacobian_derivatives(model_, d.kin, base, qfull);
    for (int k = 0; k < 3; ++k) {
      const Matrix3& dJ = d.kin.dJp[k];
      const Matrix3 dJinv = -Jinv * dJ * Jinv;
      const double dn1 = (Jp.cwiseProduct(dJ)).sum() / n1;
      const double dn2 = (Jinv.cwiseProduct(dJinv)).sum() / n2;
      domega[k] = (dn1 * n2 + n1 * dn2) / 3.0;
    }
    return true;
  }

  // sqrt(det J J^T) does not depend on the base pose (J's world rows are the body rows rotated
  // about z), so without the pose in the state the body frame serves.
  bool manipulability_at(MpmStageData& d, const VecRef& x, bool diff, double& w, Vector5& dw) const {
    const BasePose base = L_.base >= 0 ? BasePose{x[L_.base], x[L_.base + 1], x[L_.base + 2]} : BasePose{0, 0, 0};
    if (forward_kinematics(model_, d.kin, base, d.q) != FkFailure::none) {
      if (!diff) return false;
      throw InputError("manipulability", "the Delta cannot be assembled");
    }
    jacobian(model_, d.kin, base, d.q);
    kinematic_indices(model_, d.kin);
    w = d.kin.manipulability;
    if (diff) {
      jacobian_derivatives(model_, d.kin, base, d.q);
      dw = manipulability_gradient(d.kin);
    }
    return true;
  }

  Model model_;
  Weights weights_;
  Discretisation disc_;
  StateLayout L_;
  double hs_;
  Vector5 vs_;
  int k_;
  std::vector<Block> blocks_;
  std::optional<ViaPoint> via_;
  double manip_min_;
  std::vector<RefinementRow> refinement_;
  std::vector<double> tau_points_;  // distinct fractions of the refinement's torque rows
  std::vector<int> tau_point_of_;   // per refinement row: its index in tau_points_ (-1: not tau)
  std::vector<double> refinement_bound_, refinement_scale_;  // per refinement row
  Vector5 U_sqrt_, Q_sqrt_;
};

/// Terminal knot: the goal (joints or world pose), zero final rates (and the final acceleration
/// for piecewise-linear), the joint limits and the torque limits at the last knot.
struct MpmTerminalData : optim::TerminalData {
  MpmTerminalData(const Model& model, int nx, int nc)
      : TerminalData(nx, nc), dyn(model), kin(model), Jtau(Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, nx)) {}
  DynamicsData dyn;
  Data kin;
  Eigen::Matrix<double, 5, Eigen::Dynamic> Jtau;  // torque Jacobian wrt x (sized once)
};

class MpmTerminal final : public optim::TerminalModel {
 public:
  MpmTerminal(const Transcription& tr, int n_eq)
      : TerminalModel(tr.layout.nx, n_eq, 20),
        model_(tr.model),
        goal_(tr.task.goal),
        disc_(tr.task.discretisation),
        L_(tr.layout) {}

  std::unique_ptr<optim::TerminalData> create_data() const override {
    return std::make_unique<MpmTerminalData>(model_, nx(), nc());
  }
  void calc(optim::TerminalData& d, const VecRef& x) const override {
    if (!evaluate(static_cast<MpmTerminalData&>(d), x, false)) d.cost = std::numeric_limits<double>::quiet_NaN();
  }
  void calc_diff(optim::TerminalData& d, const VecRef& x) const override {
    evaluate(static_cast<MpmTerminalData&>(d), x, true);
  }
  std::string constraint_name(int row) const override {
    static const char* axes[] = {"x", "y", "z", "phi"};
    const int ng = goal_rows();
    if (row < ng)
      return goal_.kind == Goal::Kind::joints ? std::string("goal q ") + kJointNames[row]
                                              : std::string("goal pose ") + axes[row];
    row -= ng;
    if (row < 5) return std::string("final rate qd ") + kJointNames[row] + " = 0";
    row -= 5;
    if (pl() && row < 5) return std::string("final acceleration qdd ") + kJointNames[row];
    if (pl()) row -= 5;
    const int j = row % 5;
    switch (row / 5) {
      case 0: return std::string("q ") + kJointNames[j] + " <= q_max at the last knot";
      case 1: return std::string("q ") + kJointNames[j] + " >= q_min at the last knot";
      case 2: return std::string("tau ") + kJointNames[j] + " <= tau_max at the last knot";
      default: return std::string("tau ") + kJointNames[j] + " >= tau_min at the last knot";
    }
  }

 private:
  bool pl() const { return disc_ == Discretisation::piecewise_linear; }
  int goal_rows() const { return goal_.kind == Goal::Kind::joints ? 5 : 4; }

  // As MpmStage::evaluate: without diff, false outside the model's domain; with diff, it throws.
  bool evaluate(MpmTerminalData& d, const VecRef& x, bool diff) const {
    const Limits& lim = model_.limits;
    const Vector5 q = x.segment<5>(L_.q), qd = x.segment<5>(L_.qd);
    const Vector5 a = pl() ? Vector5(x.segment<5>(L_.qdd)) : Vector5::Zero();
    d.cost = 0;
    int row = 0;
    Vector4 pose;
    Eigen::Matrix<double, 4, 6> Jpose;
    if (goal_.kind == Goal::Kind::joints) {
      d.c.head<5>() = q - goal_.q;
    } else {
      if (!world_pose_and_jacobian(model_, d.kin, x.segment<3>(L_.base), q.tail<3>(), pose, diff ? &Jpose : nullptr)) {
        if (!diff) return false;
        throw InputError("goal", "the Delta cannot be assembled at the last knot");
      }
      d.c.head<4>() = (pose - goal_.pose).cwiseQuotient(kPoseRowScale);
    }
    row = goal_rows();
    d.c.segment<5>(row) = qd.cwiseQuotient(lim.qd_max);
    row += 5;
    if (pl()) {
      d.c.segment<5>(row) = (a - goal_.qdd).cwiseQuotient(lim.qdd_max);
      row += 5;
    }
    const int ineq = row;
    d.c.segment<5>(row) = q - lim.q_max;
    d.c.segment<5>(row + 5) = lim.q_min - q;
    const Vector5 ts = lim.tau_min.cwiseAbs().cwiseMax(lim.tau_max.cwiseAbs());
    if (diff)
      inverse_dynamics_derivatives(model_, d.dyn, q, qd, a);
    else if (!try_inverse_dynamics(model_, d.dyn, q, qd, a))
      return false;
    d.c.segment<5>(row + 10) = (d.dyn.tau - lim.tau_max).cwiseQuotient(ts);
    d.c.segment<5>(row + 15) = (lim.tau_min - d.dyn.tau).cwiseQuotient(ts);
    if (!diff) return true;
    d.lx.setZero();
    d.lxx.setZero();
    d.Cx.setZero();
    if (goal_.kind == Goal::Kind::joints) {
      d.Cx.block(0, L_.q, 5, 5).setIdentity();
    } else {
      d.Cx.block(0, L_.base, 4, 3) = kPoseRowScale.cwiseInverse().asDiagonal() * Jpose.leftCols<3>();
      d.Cx.block(0, L_.q + 2, 4, 3) = kPoseRowScale.cwiseInverse().asDiagonal() * Jpose.rightCols<3>();
    }
    row = goal_rows();
    d.Cx.block(row, L_.qd, 5, 5) = lim.qd_max.cwiseInverse().asDiagonal();
    row += 5;
    if (pl()) {
      d.Cx.block(row, L_.qdd, 5, 5) = lim.qdd_max.cwiseInverse().asDiagonal();
      row += 5;
    }
    d.Cx.block(ineq, L_.q, 5, 5).setIdentity();
    d.Cx.block(ineq + 5, L_.q, 5, 5) = -Eigen::Matrix<double, 5, 5>::Identity();
    auto& Jt = d.Jtau;
    Jt.setZero();
    Jt.middleCols(L_.q + 2, 3) = d.dyn.dtau_ds.rightCols<3>();
    Jt.middleCols(L_.qd, 5) = d.dyn.dtau_dqd;
    if (pl()) Jt.middleCols(L_.qdd, 5) = d.dyn.dtau_dqdd;
    d.Cx.middleRows(ineq + 10, 5) = ts.cwiseInverse().asDiagonal() * Jt;
    d.Cx.middleRows(ineq + 15, 5) = -d.Cx.middleRows(ineq + 10, 5);
    return true;
  }

  Model model_;
  Goal goal_;
  Discretisation disc_;
  StateLayout L_;
};

/// The state holds the elapsed time only for a via-point at a given time, and the base pose only
/// for a world goal or a world via-point: nothing else depends on them (the cost and every other
/// row are functions of the joint state), so carrying them would only widen every Riccati stage
/// (19 -> 15 states for the thesis cases). The knots get both back by integration.
StateLayout layout_for(const Task& task) {
  bool time = false, base = task.goal.kind != Goal::Kind::joints;
  for (const ViaPoint& vp : task.via_points) {
    time = time || vp.timed();
    base = base || vp.kind != ViaPoint::Kind::joints;
  }
  StateLayout L;
  int next = 0;
  auto take = [&next](int n) {
    const int at = next;
    next += n;
    return at;
  };
  L.t = time ? take(1) : -1;
  L.base = base ? take(3) : -1;
  L.q = take(5);
  L.qd = take(5);
  switch (task.discretisation) {
    case Discretisation::piecewise_linear: L.qdd = take(5); break;
    case Discretisation::piecewise_constant: break;
    case Discretisation::adams_bashforth:
      L.qd_prev = take(5);
      L.v_prev = take(5);
      break;
  }
  L.nx = next;
  return L;
}

/// A joint goal for the warm start of a world-pose goal: the base drives along the circular arc
/// that starts tangent to its heading and ends where the Delta, at its start platform position,
/// puts P over the goal point; the Delta angles then come from the IK at that base.
Vector5 warm_start_goal(const Model& model, const Task& task) {
  if (task.goal.kind == Goal::Kind::joints) return task.goal.q;
  Data kin(model);
  if (forward_kinematics(model, kin, task.start_base, task.start_q) != FkFailure::none)
    throw InputError("start.q", "the Delta cannot be assembled");
  Vector3 p_b = kin.platform;
  p_b.z() = task.goal.pose[2] - model.geometry.h;
  // Platform offset in the base frame (P relative to M), rotated by the goal heading.
  const double phi = task.goal.pose[3];
  const Vector3 off = Vector3(-model.geometry.l_b + p_b.x(), p_b.y(), 0);
  const Vector3 m_goal = Vector3(task.goal.pose[0], task.goal.pose[1], 0) - rotation_z(phi) * off;
  // Arc from the start base pose to m_goal: in the start frame, the chord (cx, cy) is reached by an
  // arc of heading change dphi = 2 atan2(cy, cx) and length L = R dphi with R = (cx^2+cy^2)/(2 cy).
  const BasePose& b0 = task.start_base;
  const double c0 = std::cos(b0.phi), s0 = std::sin(b0.phi);
  const double dx = m_goal.x() - b0.x, dy = m_goal.y() - b0.y;
  const double cx = c0 * dx + s0 * dy, cy = -s0 * dx + c0 * dy;
  const double chord2 = cx * cx + cy * cy;
  double dphi = 2 * std::atan2(cy, cx), length = 0;
  if (std::abs(cy) < 1e-9) {
    dphi = 0;
    length = cx;
  } else {
    length = chord2 / (2 * cy) * dphi;
  }
  const double r = model.geometry.r, d = model.geometry.d;
  // v t = r/2 (dL + dR), dphi = r/d (dR - dL)
  const double sum = 2 * length / r, diffw = dphi * d / r;
  Vector5 q = task.start_q;
  q[0] += 0.5 * (sum - diffw);
  q[1] += 0.5 * (sum + diffw);
  const DeltaIkResult ik = delta_ik(model, p_b);
  if (ik.reachable) q.tail<3>() = ik.theta;
  for (int i = 0; i < 5; ++i) q[i] = std::clamp(q[i], model.limits.q_min[i], model.limits.q_max[i]);
  return q;
}

}  // namespace

QuantityLimits quantity_limits(const Model& model, LimitedQuantity which) {
  const Limits& L = model.limits;
  switch (which) {
    case LimitedQuantity::q: return {L.q_min, L.q_max, Vector5::Ones()};
    case LimitedQuantity::qd: return {-L.qd_max, L.qd_max, L.qd_max};
    case LimitedQuantity::tau: return {L.tau_min, L.tau_max, L.tau_min.cwiseAbs().cwiseMax(L.tau_max.cwiseAbs())};
  }
  throw std::logic_error("quantity_limits");
}

Transcription transcribe(const Model& model_in, const Task& task,
                         const std::vector<std::vector<RefinementRow>>& refinement_rows) {
  Transcription tr;
  tr.model = apply_limit_overrides(model_in, task);
  validate_task(tr.model, task);
  tr.task = task;
  const int N = task.N;
  if (!refinement_rows.empty() && static_cast<int>(refinement_rows.size()) != N)
    throw std::invalid_argument("transcribe: refinement_rows must be empty or one list per interval");
  for (const auto& rows : refinement_rows)
    for (const RefinementRow& r : rows)
      if (!(r.at > 0 && r.at < 1) || r.joint < 0 || r.joint > 4 || !(r.margin >= 0))
        throw std::invalid_argument("transcribe: a refinement row must lie inside its interval, with a margin >= 0");
  tr.refinement_rows = refinement_rows;
  const Discretisation disc = task.discretisation;
  const bool pl = disc == Discretisation::piecewise_linear;
  tr.layout = layout_for(task);
  const StateLayout& L = tr.layout;
  const Limits& lim = tr.model.limits;

  // Warm start: the cycloidal minimum-time trajectory to the (joint) goal (thesis 7.4.1).
  const Vector5 q_goal = warm_start_goal(tr.model, task);
  const CycloidProfile prof = cycloid_min_time(tr.model, task.start_q, q_goal, "start.q", "goal.q");
  const double T = prof.duration > 0 ? prof.duration : N * lim.h_min;
  const double h0 = std::clamp(T / N, lim.h_min, lim.h_max);
  tr.h_scale = h0;
  tr.v_scale = pl ? lim.qddd_max : lim.qdd_max;
  tr.warm_start_duration = h0 * N;
  tr.warm_start.assign(N, Eigen::VectorXd::Zero(6));
  for (int k = 0; k < N; ++k) {
    const CycloidState s0 = cycloid_state(prof, k * h0), s1 = cycloid_state(prof, (k + 1) * h0);
    const Vector5 v = pl ? Vector5((s1.qdd - s0.qdd) / h0) : Vector5((s1.qd - s0.qd) / h0);
    tr.warm_start[k][0] = 1.0;
    tr.warm_start[k].tail<5>() = v.cwiseQuotient(tr.v_scale).cwiseMax(-1.0).cwiseMin(1.0);
  }

  // Via-point knots.
  const int nv = static_cast<int>(task.via_points.size());
  std::vector<const ViaPoint*> via_at(N, nullptr);
  for (int i = 0; i < nv; ++i) {
    const ViaPoint& vp = task.via_points[i];
    int k = vp.knot;
    if (k < 0)
      k = vp.timed() ? static_cast<int>(std::lround(N * vp.time / tr.warm_start_duration))
                     : static_cast<int>(std::lround(double(i + 1) * N / (nv + 1)));
    k = std::clamp(k, 1, N - 1);
    if (via_at[k])
      throw InputError("via_points[" + std::to_string(i) + "]",
                       "two via-points on knot " + std::to_string(k) + " (set `knot` or increase N)");
    via_at[k] = &vp;
    tr.via_knots.push_back(k);
  }

  std::vector<Block> blocks =
      pl ? std::vector<Block>{Block::q_knot,  Block::qd_knot, Block::qdd_knot, Block::tau_knot,
                              Block::tau_mid, Block::q_mid,   Block::qd_mid}
         : std::vector<Block>{Block::q_knot, Block::qd_knot, Block::tau_knot, Block::tau_mid, Block::q_mid};
  const int n_in = 10 * static_cast<int>(blocks.size()) + (task.manipulability_min > 0 ? 1 : 0);
  for (int k = 0; k < N; ++k) {
    const ViaPoint* vp = via_at[k];
    int n_eq = 0;
    if (vp)
      n_eq = (vp->kind == ViaPoint::Kind::joints ? 5
              : vp->kind == ViaPoint::Kind::pose ? 4
                                                 : 3) +
             (vp->timed() ? 1 : 0);
    tr.problem.stages.push_back(std::make_shared<MpmStage>(
        tr, k, n_eq, n_in, blocks, vp, refinement_rows.empty() ? std::vector<RefinementRow>{} : refinement_rows[k]));
  }
  const int n_eq_terminal = (task.goal.kind == Goal::Kind::joints ? 5 : 4) + 5 + (pl ? 5 : 0);
  tr.problem.terminal = std::make_shared<MpmTerminal>(tr, n_eq_terminal);

  tr.problem.x0 = Eigen::VectorXd::Zero(L.nx);
  if (L.base >= 0) {
    tr.problem.x0[L.base] = task.start_base.x;
    tr.problem.x0[L.base + 1] = task.start_base.y;
    tr.problem.x0[L.base + 2] = task.start_base.phi;
  }
  tr.problem.x0.segment<5>(L.q) = task.start_q;
  tr.problem.x0.segment<5>(L.qd) = task.start_qd;
  if (pl) tr.problem.x0.segment<5>(L.qdd) = task.start_qdd;
  if (L.qd_prev >= 0) tr.problem.x0.segment<5>(L.qd_prev) = task.start_qd;
  tr.problem.check();
  return tr;
}

std::vector<Eigen::VectorXd> controls_from_knots(const Transcription& tr, const std::vector<Knot>& knots) {
  const int N = tr.task.N;
  if (static_cast<int>(knots.size()) != N + 1)
    throw InputError("warm start",
                     "has " + std::to_string(knots.size()) + " knots, the task needs " + std::to_string(N + 1));
  std::vector<Eigen::VectorXd> us(N, Eigen::VectorXd::Zero(6));
  const bool pl = tr.task.discretisation == Discretisation::piecewise_linear;
  for (int k = 0; k < N; ++k) {
    const double h = knots[k].h;
    us[k][0] = h / tr.h_scale;
    const Vector5 v = pl ? Vector5((knots[k + 1].qdd - knots[k].qdd) / h) : knots[k].qdd;
    us[k].tail<5>() = v.cwiseQuotient(tr.v_scale);
  }
  return us;
}

std::vector<Knot> knots_from_solution(const Transcription& tr, const std::vector<Eigen::VectorXd>& xs,
                                      const std::vector<Eigen::VectorXd>& us) {
  const StateLayout& L = tr.layout;
  const int N = tr.task.N;
  const Discretisation disc = tr.task.discretisation;
  const bool pl = disc == Discretisation::piecewise_linear;
  std::vector<Knot> knots(N + 1);
  DynamicsData dyn(tr.model);
  Data kin(tr.model);
  for (int k = 0; k <= N; ++k) {
    const Eigen::VectorXd& x = xs[k];
    Knot& kn = knots[k];
    kn.h = k < N ? tr.h_scale * us[k][0] : 0.0;
    kn.q = x.segment<5>(L.q);
    kn.qd = x.segment<5>(L.qd);
    if (pl)
      kn.qdd = x.segment<5>(L.qdd);
    else
      kn.qdd = k < N ? Vector5(tr.v_scale.cwiseProduct(us[k].tail<5>())) : Vector5::Zero();
    // The time and the base pose: from the state where it carries them, else integrated along
    // the intervals exactly as the transition would have.
    if (k == 0) {
      kn.t = 0;
      kn.base = tr.task.start_base;
    } else {
      const Knot& prev = knots[k - 1];
      kn.t = prev.t + prev.h;
      const Vector5 v = tr.v_scale.cwiseProduct(us[k - 1].tail<5>());
      const Vector5 v_prev = L.v_prev >= 0 ? Vector5(xs[k - 1].segment<5>(L.v_prev)) : Vector5::Zero();
      const IntervalInputs in = interval_inputs(disc, k - 1, prev.qdd, v, v_prev);
      kn.base = integrate_base_polynomial(tr.model, prev.base, prev.qd.head<2>(), in.acc0.head<2>(), in.jerk.head<2>(),
                                          prev.h);
    }
    if (L.t >= 0) kn.t = x[L.t];
    if (L.base >= 0) kn.base = {x[L.base], x[L.base + 1], x[L.base + 2]};
    try {
      kn.tau = inverse_dynamics(tr.model, dyn, kn.q, kn.qd, kn.qdd);
    } catch (const InputError&) {
      kn.tau.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    if (forward_kinematics(tr.model, kin, kn.base, kn.q) == FkFailure::none)
      kn.pose = kin.pose;
    else
      kn.pose.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  return knots;
}

IntervalState interval_state(Discretisation d, const Knot& a, const Knot& b, double s) {
  const double h = a.h, t = s * h;
  IntervalState st;
  switch (d) {
    case Discretisation::piecewise_linear: {
      const Vector5 j = (b.qdd - a.qdd) / h;
      st.q = a.q + a.qd * t + a.qdd * (t * t / 2) + j * (t * t * t / 6);
      st.qd = a.qd + a.qdd * t + j * (t * t / 2);
      st.qdd = a.qdd + j * t;
      st.qddd = j;
      break;
    }
    case Discretisation::piecewise_constant:
      st.q = a.q + a.qd * t + a.qdd * (t * t / 2);
      st.qd = a.qd + a.qdd * t;
      st.qdd = a.qdd;
      st.qddd.setZero();
      break;
    case Discretisation::adams_bashforth: {
      // Cubic Hermite through the knots' positions and rates (the scheme defines only knots).
      const double s2 = s * s, s3 = s2 * s;
      st.q =
          (2 * s3 - 3 * s2 + 1) * a.q + (s3 - 2 * s2 + s) * h * a.qd + (-2 * s3 + 3 * s2) * b.q + (s3 - s2) * h * b.qd;
      st.qd = ((6 * s2 - 6 * s) * a.q + (3 * s2 - 4 * s + 1) * h * a.qd + (-6 * s2 + 6 * s) * b.q +
               (3 * s2 - 2 * s) * h * b.qd) /
              h;
      st.qdd = ((12 * s - 6) * a.q + (6 * s - 4) * h * a.qd + (-12 * s + 6) * b.q + (6 * s - 2) * h * b.qd) / (h * h);
      st.qddd = (12 * a.q + 6 * h * a.qd - 12 * b.q + 6 * h * b.qd) / (h * h * h);
      break;
    }
  }
  return st;
}

}  // namespace mpm::planning
