// ANFIS: evaluation, subtractive clustering, hybrid / Levenberg–Marquardt training, JSON and FLL.
// Conventions (docs/anfis.md): inputs and outputs are min-max scaled to [0, 1] over the training
// split; premises and consequents live in that scaled space; the premise parameter vector is
// rule-major: rule r contributes [c_r1..c_rn, w_r1..w_rn, (b_r1..b_rn for the bell)].
#include "mpm/learning/anfis.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"

namespace mpm::learning {

const char* to_string(MembershipShape s) {
  switch (s) {
    case MembershipShape::gaussian: return "gaussian";
    case MembershipShape::generalized_bell: return "generalized_bell";
  }
  return "unknown";
}

namespace {

constexpr double kMinWidth = 1e-4;  // scaled units: keeps a premise from collapsing to a spike
constexpr double kMinSlope = 0.5;   // bell: 2b >= 1 keeps d(mu)/dc bounded at the centre
constexpr double kMaxSlope = 100.0;

int premise_terms(MembershipShape s) { return s == MembershipShape::gaussian ? 2 : 3; }

// log mu(x); the product t-norm becomes a sum, and normalising in log space cannot underflow.
inline double log_membership(MembershipShape shape, double x, double c, double w, double b) {
  const double z = (x - c) / w;
  if (shape == MembershipShape::gaussian) return -0.5 * z * z;
  return -std::log1p(std::pow(std::abs(z), 2.0 * b));
}

// d(log mu)/d(c, w, b) at x (b's entry unused for the Gaussian).
inline void log_membership_derivatives(MembershipShape shape, double x, double c, double w, double b, double d[3]) {
  const double z = (x - c) / w;
  if (shape == MembershipShape::gaussian) {
    d[0] = z / w;
    d[1] = z * z / w;
    d[2] = 0;
    return;
  }
  const double az = std::abs(z);
  if (az == 0.0) {
    d[0] = d[1] = d[2] = 0;  // at the centre (for b = 1/2, d/dc's one-sided limits average to 0)
    return;
  }
  const double u = std::pow(az, 2.0 * b);
  const double mu = 1.0 / (1.0 + u);
  const double u_over_z = u / z;  // sign(z) |z|^(2b-1)
  d[0] = mu * 2.0 * b * u_over_z / w;
  d[1] = mu * 2.0 * b * u / w;
  d[2] = -mu * 2.0 * u * std::log(az);
}

struct Premises {
  Eigen::MatrixXd centers, widths, slopes;  // rules x inputs (slopes empty for the Gaussian)
};

// Normalised firing (N x R) of scaled inputs Xs (N x n), and the row maxima of the raw firing.
void normalised_firing(MembershipShape shape, const Premises& p, const Eigen::MatrixXd& Xs, Eigen::MatrixXd& WN) {
  const Eigen::Index N = Xs.rows(), n = Xs.cols(), R = p.centers.rows();
  WN.resize(N, R);
  const bool bell = shape == MembershipShape::generalized_bell;
  for (Eigen::Index r = 0; r < R; ++r)
    for (Eigen::Index k = 0; k < N; ++k) {
      double l = 0;
      for (Eigen::Index i = 0; i < n; ++i)
        l += log_membership(shape, Xs(k, i), p.centers(r, i), p.widths(r, i), bell ? p.slopes(r, i) : 0.0);
      WN(k, r) = l;
    }
  for (Eigen::Index k = 0; k < N; ++k) {
    const double m = WN.row(k).maxCoeff();
    double sum = 0;
    for (Eigen::Index r = 0; r < R; ++r) sum += (WN(k, r) = std::exp(WN(k, r) - m));
    WN.row(k) /= sum;
  }
}

// A (N x R(n+1)): row k is [wn_k1 [xs_k; 1], ..., wn_kR [xs_k; 1]].
void build_regressor(const Eigen::MatrixXd& WN, const Eigen::MatrixXd& Xs, Eigen::MatrixXd& A) {
  const Eigen::Index N = Xs.rows(), n = Xs.cols(), R = WN.cols();
  A.resize(N, R * (n + 1));
  for (Eigen::Index r = 0; r < R; ++r) {
    A.middleCols(r * (n + 1), n) = WN.col(r).asDiagonal() * Xs;
    A.col(r * (n + 1) + n) = WN.col(r);
  }
}

// Consequents by ridge least squares: min ||A P - Ys||^2 / N + ridge ||P||^2. The normal
// matrix is factored once and solved for every output column together.
bool solve_consequents(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Ys, double ridge, Eigen::MatrixXd& AtA,
                       Eigen::MatrixXd& P) {
  const Eigen::Index M = A.cols();
  AtA.setZero(M, M);
  AtA.selfadjointView<Eigen::Lower>().rankUpdate(A.transpose());
  AtA.diagonal().array() += ridge * static_cast<double>(A.rows());
  const Eigen::MatrixXd AtY = A.transpose() * Ys;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(AtA);
  if (ldlt.info() == Eigen::Success) {
    P = ldlt.solve(AtY);
    if (P.allFinite()) return true;
  }
  // Singular (a rule that no sample fires, with ridge 0): retry with a ridge of 1e-10 of the
  // mean diagonal rather than fail.
  AtA.diagonal().array() += 1e-10 * std::max(AtA.diagonal().mean(), 1e-300);
  ldlt.compute(AtA);
  if (ldlt.info() != Eigen::Success) return false;
  P = ldlt.solve(AtY);
  return P.allFinite();
}

struct Split {
  Eigen::MatrixXd xs, ys;  // scaled
};

// Per-sample, per-rule sensitivities after a forward pass with consequents P:
//   h_kr = wn_kr (f_kr - yhat_k) (O-vector; d yhat_k / d log w_kr), q_kr = h_kr . e_k.
struct Sensitivities {
  Eigen::MatrixXd yhat, err;  // N x O (scaled)
  Eigen::MatrixXd q;          // N x R
  Eigen::MatrixXd H;          // N x (R O), only when asked (LM)
};

void compute_sensitivities(const Eigen::MatrixXd& Xs, const Eigen::MatrixXd& Ys, const Eigen::MatrixXd& WN,
                           const Eigen::MatrixXd& A, const Eigen::MatrixXd& P, bool keep_h, Sensitivities& s) {
  const Eigen::Index N = Xs.rows(), n = Xs.cols(), R = WN.cols(), O = Ys.cols();
  s.yhat.noalias() = A * P;
  s.err = s.yhat - Ys;
  s.q.resize(N, R);
  if (keep_h) s.H.resize(N, R * O);
  const Eigen::VectorXd err_dot_yhat = s.err.cwiseProduct(s.yhat).rowwise().sum();
  Eigen::MatrixXd F(N, O);
  for (Eigen::Index r = 0; r < R; ++r) {
    // f_kr = P_r^T [xs_k; 1]: the rule's own linear output.
    F.noalias() = Xs * P.middleRows(r * (n + 1), n);
    F.rowwise() += P.row(r * (n + 1) + n);
    s.q.col(r) = WN.col(r).cwiseProduct(F.cwiseProduct(s.err).rowwise().sum() - err_dot_yhat);
    if (keep_h) s.H.middleCols(r * O, O) = WN.col(r).asDiagonal() * (F - s.yhat);
  }
}

// d(log mu_kri)/d(theta) for every sample: N x (R n T), rule-major columns.
void premise_derivatives(MembershipShape shape, const Premises& p, const Eigen::MatrixXd& Xs, Eigen::MatrixXd& Phi) {
  const Eigen::Index N = Xs.rows(), n = Xs.cols(), R = p.centers.rows();
  const int T = premise_terms(shape);
  const bool bell = shape == MembershipShape::generalized_bell;
  Phi.resize(N, R * n * T);
  double d[3];
  for (Eigen::Index r = 0; r < R; ++r)
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index k = 0; k < N; ++k) {
        log_membership_derivatives(shape, Xs(k, i), p.centers(r, i), p.widths(r, i), bell ? p.slopes(r, i) : 0.0, d);
        for (int t = 0; t < T; ++t) Phi(k, (r * T + t) * n + i) = d[t];
      }
}

// Gradient of the scaled SSE: dE/dtheta_rit = 2 sum_k q_kr dlogmu_kri/dtheta_t.
Eigen::VectorXd sse_gradient(const Eigen::MatrixXd& q, const Eigen::MatrixXd& Phi, Eigen::Index n, int T) {
  const Eigen::Index R = q.cols();
  Eigen::VectorXd g(R * n * T);
  for (Eigen::Index r = 0; r < R; ++r)
    g.segment(r * n * T, n * T).noalias() = 2.0 * Phi.middleCols(r * n * T, n * T).transpose() * q.col(r);
  return g;
}

Eigen::VectorXd pack(const Premises& p, MembershipShape shape) {
  const Eigen::Index R = p.centers.rows(), n = p.centers.cols();
  const int T = premise_terms(shape);
  Eigen::VectorXd theta(R * n * T);
  for (Eigen::Index r = 0; r < R; ++r) {
    theta.segment((r * T + 0) * n, n) = p.centers.row(r).transpose();
    theta.segment((r * T + 1) * n, n) = p.widths.row(r).transpose();
    if (T == 3) theta.segment((r * T + 2) * n, n) = p.slopes.row(r).transpose();
  }
  return theta;
}

void unpack(const Eigen::VectorXd& theta, MembershipShape shape, Premises& p) {
  const Eigen::Index R = p.centers.rows(), n = p.centers.cols();
  const int T = premise_terms(shape);
  for (Eigen::Index r = 0; r < R; ++r) {
    p.centers.row(r) = theta.segment((r * T + 0) * n, n).transpose();
    p.widths.row(r) = theta.segment((r * T + 1) * n, n).transpose().cwiseMax(kMinWidth);
    if (T == 3) p.slopes.row(r) = theta.segment((r * T + 2) * n, n).transpose().cwiseMax(kMinSlope).cwiseMin(kMaxSlope);
  }
}

// RMSE in unscaled units of scaled residuals E (N x O).
double unscaled_rmse(const Eigen::MatrixXd& E, const Eigen::VectorXd& scale) {
  if (E.size() == 0) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt((E * scale.asDiagonal()).squaredNorm() / static_cast<double>(E.size()));
}

// Uniform integer in [0, n) from raw mt19937_64 words (the standard fixes the engine's output,
// not the distributions'), by rejection of the 2^64 mod n lowest words.
std::uint64_t uniform_below(std::mt19937_64& g, std::uint64_t n) {
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t v = g();
    if (v >= threshold) return v % n;
  }
}

}  // namespace

int Anfis::parameters() const {
  return rules() * inputs() * premise_terms(shape) + static_cast<int>(consequents.size());
}

AnfisWorkspace::AnfisWorkspace(const Anfis& anfis)
    : xs(anfis.inputs()),
      firing(anfis.rules()),
      normalised(anfis.rules()),
      regressor(anfis.rules() * (anfis.inputs() + 1)),
      output(anfis.outputs()) {}

const Eigen::VectorXd& evaluate(const Anfis& anfis, AnfisWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x) {
  const int n = anfis.inputs(), R = anfis.rules();
  const bool bell = anfis.shape == MembershipShape::generalized_bell;
  ws.xs = (x - anfis.input_offset).cwiseQuotient(anfis.input_scale);
  double max_log = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < R; ++r) {
    double l = 0;
    for (int i = 0; i < n; ++i)
      l += log_membership(anfis.shape, ws.xs[i], anfis.centers(r, i), anfis.widths(r, i),
                          bell ? anfis.slopes(r, i) : 0.0);
    ws.firing[r] = l;
    max_log = std::max(max_log, l);
  }
  double sum = 0;
  for (int r = 0; r < R; ++r) {
    sum += (ws.normalised[r] = std::exp(ws.firing[r] - max_log));
    ws.firing[r] = std::exp(ws.firing[r]);
  }
  ws.normalised /= sum;
  ws.max_firing = std::exp(max_log);
  for (int r = 0; r < R; ++r) {
    ws.regressor.segment(r * (n + 1), n) = ws.normalised[r] * ws.xs;
    ws.regressor[r * (n + 1) + n] = ws.normalised[r];
  }
  ws.output.noalias() = anfis.consequents.transpose() * ws.regressor;
  ws.output = anfis.output_offset + anfis.output_scale.cwiseProduct(ws.output);
  return ws.output;
}

bool in_domain(const Anfis& anfis, const Eigen::Ref<const Eigen::VectorXd>& x, double margin) {
  if (x.size() != anfis.inputs()) return false;
  for (int i = 0; i < anfis.inputs(); ++i) {
    const double extent = anfis.domain_max[i] - anfis.domain_min[i];
    if (!(x[i] >= anfis.domain_min[i] - margin * extent && x[i] <= anfis.domain_max[i] + margin * extent)) return false;
  }
  return true;
}

void premise_jacobian(const Anfis& anfis, AnfisWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::MatrixXd& jacobian) {
  const int n = anfis.inputs(), R = anfis.rules(), O = anfis.outputs();
  const int T = premise_terms(anfis.shape);
  const bool bell = anfis.shape == MembershipShape::generalized_bell;
  evaluate(anfis, ws, x);
  jacobian.resize(O, R * n * T);
  // ys = (y - offset) / scale; dy/dtheta = scale .* wn_r (f_r - ys) dlogmu/dtheta.
  const Eigen::VectorXd ys = (ws.output - anfis.output_offset).cwiseQuotient(anfis.output_scale);
  double d[3];
  for (int r = 0; r < R; ++r) {
    Eigen::VectorXd f = anfis.consequents.middleRows(r * (n + 1), n).transpose() * ws.xs;
    f += anfis.consequents.row(r * (n + 1) + n).transpose();
    const Eigen::VectorXd h = ws.normalised[r] * anfis.output_scale.cwiseProduct(f - ys);
    for (int i = 0; i < n; ++i) {
      log_membership_derivatives(anfis.shape, ws.xs[i], anfis.centers(r, i), anfis.widths(r, i),
                                 bell ? anfis.slopes(r, i) : 0.0, d);
      for (int t = 0; t < T; ++t) jacobian.col((r * T + t) * n + i) = h * d[t];
    }
  }
}

Eigen::VectorXd premise_gradient(const Anfis& anfis, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y) {
  if (X.cols() != anfis.inputs() || Y.cols() != anfis.outputs() || X.rows() != Y.rows())
    throw std::invalid_argument("premise_gradient: sizes do not match the ANFIS");
  const Eigen::MatrixXd Xs =
      (X.rowwise() - anfis.input_offset.transpose()) * anfis.input_scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd Ys =
      (Y.rowwise() - anfis.output_offset.transpose()) * anfis.output_scale.cwiseInverse().asDiagonal();
  const Premises p{anfis.centers, anfis.widths, anfis.slopes};
  Eigen::MatrixXd WN, A, Phi;
  normalised_firing(anfis.shape, p, Xs, WN);
  build_regressor(WN, Xs, A);
  Sensitivities s;
  compute_sensitivities(Xs, Ys, WN, A, anfis.consequents, false, s);
  premise_derivatives(anfis.shape, p, Xs, Phi);
  return sse_gradient(s.q, Phi, anfis.inputs(), premise_terms(anfis.shape));
}

// ---------------------------------------------------------------- subtractive clustering

Eigen::MatrixXd subtractive_clustering(const Eigen::MatrixXd& points, const SubtractiveClusteringOptions& o) {
  if (points.rows() == 0 || points.cols() == 0) throw std::invalid_argument("subtractive_clustering: no points");
  if (!points.allFinite()) throw std::invalid_argument("subtractive_clustering: non-finite points");
  if (!(o.radius > 0) || !(o.squash > 0) || !(o.accept >= o.reject) || !(o.reject >= 0) || o.max_clusters < 1)
    throw std::invalid_argument("subtractive_clustering: bad options (radius, squash > 0; accept >= reject >= 0)");
  const Eigen::Index N = points.rows(), d = points.cols();
  const Eigen::RowVectorXd lo = points.colwise().minCoeff();
  Eigen::RowVectorXd range = points.colwise().maxCoeff() - lo;
  for (Eigen::Index j = 0; j < d; ++j)
    if (range[j] <= 0) range[j] = 1;
  // Unit hypercube, one point per column (contiguous for the distance loops).
  const Eigen::MatrixXd U = ((points.rowwise() - lo).array().rowwise() / range.array()).matrix().transpose();
  const double alpha = 4.0 / (o.radius * o.radius);
  const double rb = o.squash * o.radius;
  const double beta = 4.0 / (rb * rb);

  Eigen::VectorXd potential = Eigen::VectorXd::Ones(N);
  for (Eigen::Index a = 0; a < N; ++a)
    for (Eigen::Index b = a + 1; b < N; ++b) {
      const double e = std::exp(-alpha * (U.col(a) - U.col(b)).squaredNorm());
      potential[a] += e;
      potential[b] += e;
    }
  auto argmax = [&potential]() {
    Eigen::Index k = 0;
    potential.maxCoeff(&k);  // first maximum: deterministic on ties
    return k;
  };
  std::vector<Eigen::Index> chosen;
  Eigen::Index k = argmax();
  const double first_potential = potential[k];
  for (;;) {
    chosen.push_back(k);
    if (static_cast<int>(chosen.size()) >= o.max_clusters) break;
    const double pk = potential[k];
    const Eigen::VectorXd uk = U.col(k);
    for (Eigen::Index a = 0; a < N; ++a) potential[a] -= pk * std::exp(-beta * (U.col(a) - uk).squaredNorm());
    potential[k] = 0;
    bool found = false;
    for (;;) {
      k = argmax();
      const double p = potential[k];
      if (p > o.accept * first_potential) {
        found = true;
        break;
      }
      if (p < o.reject * first_potential || p <= 0) break;
      // Grey zone (Chiu): accept when far enough from every centre for its potential.
      double dmin = std::numeric_limits<double>::infinity();
      for (Eigen::Index c : chosen) dmin = std::min(dmin, (U.col(k) - U.col(c)).norm());
      if (dmin / o.radius + p / first_potential >= 1) {
        found = true;
        break;
      }
      potential[k] = 0;
    }
    if (!found) break;
  }
  Eigen::MatrixXd centres(static_cast<Eigen::Index>(chosen.size()), d);
  for (std::size_t c = 0; c < chosen.size(); ++c) centres.row(static_cast<Eigen::Index>(c)) = points.row(chosen[c]);
  return centres;
}

// ---------------------------------------------------------------- training

Anfis train_anfis(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const TrainOptions& opt, TrainReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index N = X.rows(), n = X.cols(), O = Y.cols();
  if (n < 1 || O < 1) throw std::invalid_argument("train_anfis: need at least one input and one output");
  if (Y.rows() != N) throw std::invalid_argument("train_anfis: X and Y have different sample counts");
  if (!X.allFinite() || !Y.allFinite()) throw std::invalid_argument("train_anfis: non-finite data");
  if (!(opt.validation_fraction >= 0) || !(opt.test_fraction >= 0) ||
      !(opt.validation_fraction + opt.test_fraction < 1))
    throw std::invalid_argument("train_anfis: validation and test fractions must be >= 0 and sum below 1");
  if (opt.max_epochs < 1 || opt.patience < 1 || !(opt.ridge >= 0) || !(opt.step_size > 0) || !(opt.lm_damping > 0))
    throw std::invalid_argument("train_anfis: bad options (max_epochs, patience >= 1; ridge >= 0; steps > 0)");

  // Seeded split.
  std::vector<Eigen::Index> order(static_cast<std::size_t>(N));
  for (Eigen::Index k = 0; k < N; ++k) order[static_cast<std::size_t>(k)] = k;
  std::mt19937_64 rng(opt.seed);
  for (Eigen::Index k = N - 1; k > 0; --k)
    std::swap(order[static_cast<std::size_t>(k)], order[uniform_below(rng, static_cast<std::uint64_t>(k + 1))]);
  const auto count = [N](double fraction) { return static_cast<Eigen::Index>(std::floor(fraction * N + 0.5)); };
  const Eigen::Index n_test = count(opt.test_fraction), n_val = count(opt.validation_fraction);
  const Eigen::Index n_train = N - n_test - n_val;
  if (n_train < 2) throw std::invalid_argument("train_anfis: too few samples for the split");

  auto gather = [&](Eigen::Index begin, Eigen::Index size, Eigen::MatrixXd& x, Eigen::MatrixXd& y) {
    x.resize(size, n);
    y.resize(size, O);
    for (Eigen::Index k = 0; k < size; ++k) {
      x.row(k) = X.row(order[static_cast<std::size_t>(begin + k)]);
      y.row(k) = Y.row(order[static_cast<std::size_t>(begin + k)]);
    }
  };
  Eigen::MatrixXd Xtr, Ytr, Xva, Yva, Xte, Yte;
  gather(0, n_train, Xtr, Ytr);
  gather(n_train, n_val, Xva, Yva);
  gather(n_train + n_val, n_test, Xte, Yte);

  // Min-max scaling over the training split (a constant column keeps scale 1).
  Anfis a;
  a.shape = opt.shape;
  a.domain_min = Xtr.colwise().minCoeff().transpose();
  a.domain_max = Xtr.colwise().maxCoeff().transpose();
  a.input_offset = a.domain_min;
  a.input_scale = a.domain_max - a.domain_min;
  a.output_offset = Ytr.colwise().minCoeff().transpose();
  a.output_scale = Ytr.colwise().maxCoeff().transpose() - a.output_offset;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(a.input_scale[i] > 0)) a.input_scale[i] = 1;
  for (Eigen::Index o = 0; o < O; ++o)
    if (!(a.output_scale[o] > 0)) a.output_scale[o] = 1;
  auto scale_x = [&a](const Eigen::MatrixXd& x) -> Eigen::MatrixXd {
    return (x.rowwise() - a.input_offset.transpose()) * a.input_scale.cwiseInverse().asDiagonal();
  };
  auto scale_y = [&a](const Eigen::MatrixXd& y) -> Eigen::MatrixXd {
    return (y.rowwise() - a.output_offset.transpose()) * a.output_scale.cwiseInverse().asDiagonal();
  };
  const Split train{scale_x(Xtr), scale_y(Ytr)}, val{scale_x(Xva), scale_y(Yva)}, test{scale_x(Xte), scale_y(Yte)};

  // Structure: one rule per cluster centre; widths as genfis2 (sigma = r_a range / sqrt 8, range 1 here).
  Eigen::MatrixXd cluster_points = train.xs;
  if (opt.cluster_outputs) {
    cluster_points.resize(n_train, n + O);
    cluster_points << train.xs, train.ys;
  }
  const Eigen::MatrixXd centres = subtractive_clustering(cluster_points, opt.clustering);
  const Eigen::Index R = centres.rows();
  const int T = premise_terms(opt.shape);
  if (!(opt.width_factor > 0) || !std::isfinite(opt.width_factor))
    throw std::invalid_argument("train_anfis: width_factor must be positive and finite");
  const double sigma = opt.width_factor * opt.clustering.radius / std::sqrt(8.0);
  Premises prem;
  prem.centers = centres.leftCols(n);
  if (opt.shape == MembershipShape::gaussian) {
    prem.widths = Eigen::MatrixXd::Constant(R, n, sigma);
  } else {
    // Bell with the Gaussian's half-height point (mu = 1/2 at |x - c| = a) and slope b = 2.
    prem.widths = Eigen::MatrixXd::Constant(R, n, sigma * std::sqrt(2.0 * std::log(2.0)));
    prem.slopes = Eigen::MatrixXd::Constant(R, n, 2.0);
  }

  // Work buffers, sized once.
  Eigen::MatrixXd WN, A, AtA, P, WNv, Av, Phi;
  Sensitivities sens;
  const bool lm = opt.method == TrainingMethod::levenberg_marquardt;
  auto forward = [&](const Premises& p, const Split& s, Eigen::MatrixXd& wn, Eigen::MatrixXd& reg) {
    normalised_firing(opt.shape, p, s.xs, wn);
    build_regressor(wn, s.xs, reg);
  };
  auto sse_of = [&](const Premises& p, Eigen::MatrixXd& cons) -> double {
    forward(p, train, WN, A);
    if (!solve_consequents(A, train.ys, opt.ridge, AtA, cons)) return std::numeric_limits<double>::infinity();
    return (A * cons - train.ys).squaredNorm();
  };
  auto rmse_on = [&](const Premises& p, const Eigen::MatrixXd& cons, const Split& s) -> double {
    if (s.xs.rows() == 0) return std::numeric_limits<double>::quiet_NaN();
    forward(p, s, WNv, Av);
    return unscaled_rmse(Av * cons - s.ys, a.output_scale);
  };

  TrainReport rep;
  Premises best_prem = prem;
  Eigen::MatrixXd best_P;
  double best_score = std::numeric_limits<double>::infinity();
  int since_best = 0;
  double step = opt.step_size, damping = opt.lm_damping;
  std::vector<double> sse_history;
  double sse = sse_of(prem, P);
  if (!std::isfinite(sse))
    throw std::invalid_argument("train_anfis: the consequent least squares failed (raise ridge)");
  rep.stop_reason = "max_epochs";
  for (int epoch = 0; epoch < opt.max_epochs; ++epoch) {
    // State: premises `prem`, consequents P = LS(prem), training SSE `sse`, forward buffers WN/A.
    const double train_rmse = std::sqrt(sse / static_cast<double>(train.ys.size()));
    compute_sensitivities(train.xs, train.ys, WN, A, P, lm, sens);
    const double train_rmse_unscaled = unscaled_rmse(sens.err, a.output_scale);
    const double val_rmse = rmse_on(prem, P, val);
    rep.train_history.push_back(train_rmse_unscaled);
    rep.validation_history.push_back(val_rmse);
    sse_history.push_back(sse);
    rep.epochs = epoch + 1;
    const double score = n_val > 0 ? val_rmse : train_rmse_unscaled;
    if (score < best_score) {
      best_score = score;
      best_prem = prem;
      best_P = P;
      rep.best_epoch = epoch;
      since_best = 0;
    } else if (++since_best >= opt.patience && n_val > 0) {
      rep.stop_reason = "early_stopping";
      break;
    }
    if (!(train_rmse > 1e-12)) {
      rep.stop_reason = "converged";
      break;
    }
    if (epoch + 1 == opt.max_epochs) break;

    premise_derivatives(opt.shape, prem, train.xs, Phi);
    const Eigen::VectorXd grad = sse_gradient(sens.q, Phi, n, T);
    const double gnorm = grad.norm();
    if (!(gnorm > 0) || !std::isfinite(gnorm)) {
      rep.stop_reason = "converged";
      break;
    }
    const Eigen::VectorXd theta = pack(prem, opt.shape);
    if (!lm) {
      // Jang's rules on the step length: +10% after 4 decreases in a row, -10% after two
      // increase-decrease alternations.
      const std::size_t h = sse_history.size();
      if (h >= 5) {
        const double* e = &sse_history[h - 5];
        if (e[0] > e[1] && e[1] > e[2] && e[2] > e[3] && e[3] > e[4])
          step *= 1.1;
        else if (e[0] < e[1] && e[1] > e[2] && e[2] < e[3] && e[3] > e[4])
          step *= 0.9;
      }
      unpack(theta - (step / gnorm) * grad, opt.shape, prem);
      sse = sse_of(prem, P);
      if (!std::isfinite(sse)) {
        rep.stop_reason = "converged";
        break;
      }
    } else {
      // Gauss–Newton matrix J^T J from the per-sample structure J_k = H_k B_k:
      // block (r, s) = Phi_r^T diag(h_kr . h_ks) Phi_s.
      const Eigen::Index blk = n * T, np = R * blk;
      Eigen::MatrixXd JtJ(np, np);
      Eigen::VectorXd g(N);
      for (Eigen::Index r = 0; r < R; ++r)
        for (Eigen::Index s2 = 0; s2 <= r; ++s2) {
          const Eigen::VectorXd gk =
              sens.H.middleCols(r * O, O).cwiseProduct(sens.H.middleCols(s2 * O, O)).rowwise().sum();
          JtJ.block(r * blk, s2 * blk, blk, blk).noalias() =
              Phi.middleCols(r * blk, blk).transpose() * gk.asDiagonal() * Phi.middleCols(s2 * blk, blk);
        }
      const Eigen::VectorXd Jtr = 0.5 * grad;
      const Eigen::VectorXd diag = JtJ.diagonal();
      const double floor = 1e-12 * std::max(1e-300, diag.maxCoeff());
      bool improved = false;
      Eigen::MatrixXd P_trial;
      for (int attempt = 0; attempt < 12 && !improved; ++attempt) {
        Eigen::MatrixXd M = JtJ;
        M.diagonal() += damping * (diag.array() + floor).matrix();
        Eigen::LLT<Eigen::MatrixXd> llt(M);
        if (llt.info() == Eigen::Success) {
          const Eigen::VectorXd delta = -llt.solve(Jtr);
          Premises trial = prem;
          unpack(theta + delta, opt.shape, trial);
          const double trial_sse = sse_of(trial, P_trial);
          if (trial_sse < sse) {
            prem = trial;
            P = P_trial;
            sse = trial_sse;
            // The Gauss–Newton model holds the consequents fixed while the least squares
            // re-solves them, so accepted steps tend to be short: extend (2x, 4x, ...) while
            // the error keeps falling.
            for (double stretch = 2; stretch <= 16; stretch *= 2) {
              unpack(theta + stretch * delta, opt.shape, trial);
              const double longer_sse = sse_of(trial, P_trial);
              if (!(longer_sse < sse)) break;
              prem = trial;
              P = P_trial;
              sse = longer_sse;
            }
            sse_of(prem, P);  // the forward buffers of the kept premises
            damping = std::max(damping * 0.1, 1e-12);
            improved = true;
            break;
          }
        }
        damping = std::min(damping * 10.0, 1e12);
      }
      if (!improved) {
        sse_of(prem, P);  // restore the forward buffers of the kept premises
        rep.stop_reason = "converged";
        break;
      }
    }
  }

  a.centers = best_prem.centers;
  a.widths = best_prem.widths;
  a.slopes = best_prem.slopes;
  a.consequents = best_P;
  if (report) {
    rep.rules = static_cast<int>(R);
    rep.train_samples = static_cast<int>(n_train);
    rep.validation_samples = static_cast<int>(n_val);
    rep.test_samples = static_cast<int>(n_test);
    rep.train_rmse = rmse_on(best_prem, best_P, train);
    rep.validation_rmse = rmse_on(best_prem, best_P, val);
    rep.test_rmse = rmse_on(best_prem, best_P, test);
    rep.test_rmse_per_output = Eigen::VectorXd::Constant(O, std::numeric_limits<double>::quiet_NaN());
    if (n_test > 0) {
      forward(best_prem, test, WNv, Av);
      const Eigen::MatrixXd E = (Av * best_P - test.ys) * a.output_scale.asDiagonal();
      rep.test_rmse_per_output = (E.colwise().squaredNorm() / static_cast<double>(n_test)).cwiseSqrt().transpose();
    }
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    *report = std::move(rep);
  }
  return a;
}

// ---------------------------------------------------------------- JSON

namespace {

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v[i]);
  return j;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(std::move(row));
  }
  return j;
}

struct JsonReader {
  const nlohmann::json& j;
  const std::string& source;

  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw InputError(source, "key \"" + key + "\": " + why);
  }
  const nlohmann::json& at(const std::string& key) const {
    if (!j.contains(key)) fail(key, "missing");
    return j.at(key);
  }
  double number(const nlohmann::json& v, const std::string& key) const {
    if (!v.is_number()) fail(key, "not a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(key, "not a finite number");
    return x;
  }
  Eigen::VectorXd vector(const std::string& key, Eigen::Index size) const {
    const nlohmann::json& v = at(key);
    if (!v.is_array()) fail(key, "not an array");
    if (size >= 0 && static_cast<Eigen::Index>(v.size()) != size)
      fail(key, "has " + std::to_string(v.size()) + " entries, expected " + std::to_string(size));
    Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i)
      out[static_cast<Eigen::Index>(i)] = number(v[i], key + "[" + std::to_string(i) + "]");
    return out;
  }
  Eigen::MatrixXd matrix(const std::string& key, Eigen::Index rows, Eigen::Index cols) const {
    const nlohmann::json& v = at(key);
    if (!v.is_array()) fail(key, "not an array of rows");
    if (rows >= 0 && static_cast<Eigen::Index>(v.size()) != rows)
      fail(key, "has " + std::to_string(v.size()) + " rows, expected " + std::to_string(rows));
    // Every row's length before the allocation, so that the matrix holds only numbers the file
    // has: claimed sizes alone ("inputs": 40000 over empty rows) must not allocate gigabytes.
    for (std::size_t r = 0; r < v.size(); ++r)
      if (!v[r].is_array() || static_cast<Eigen::Index>(v[r].size()) != cols)
        fail(key + "[" + std::to_string(r) + "]", "expected an array of " + std::to_string(cols) + " numbers");
    Eigen::MatrixXd out(static_cast<Eigen::Index>(v.size()), cols);
    for (std::size_t r = 0; r < v.size(); ++r) {
      const std::string row_key = key + "[" + std::to_string(r) + "]";
      for (std::size_t c = 0; c < v[r].size(); ++c)
        out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            number(v[r][c], row_key + "[" + std::to_string(c) + "]");
    }
    return out;
  }
  std::vector<std::string> names(const std::string& key, Eigen::Index size) const {
    std::vector<std::string> out;
    if (!j.contains(key)) return out;
    const nlohmann::json& v = j.at(key);
    if (!v.is_array()) fail(key, "not an array of strings");
    if (!v.empty() && static_cast<Eigen::Index>(v.size()) != size)
      fail(key, "has " + std::to_string(v.size()) + " names, expected " + std::to_string(size) + " or none");
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_string()) fail(key + "[" + std::to_string(i) + "]", "not a string");
      out.push_back(v[i].get<std::string>());
    }
    return out;
  }
};

}  // namespace

nlohmann::json anfis_to_json(const Anfis& a) {
  nlohmann::json j;
  j["format"] = "mpmplan-anfis";
  j["version"] = 1;
  j["shape"] = to_string(a.shape);
  j["inputs"] = a.inputs();
  j["outputs"] = a.outputs();
  j["rules"] = a.rules();
  j["input_names"] = a.input_names;
  j["output_names"] = a.output_names;
  j["input_offset"] = vector_json(a.input_offset);
  j["input_scale"] = vector_json(a.input_scale);
  j["output_offset"] = vector_json(a.output_offset);
  j["output_scale"] = vector_json(a.output_scale);
  j["domain_min"] = vector_json(a.domain_min);
  j["domain_max"] = vector_json(a.domain_max);
  j["centers"] = matrix_json(a.centers);
  j["widths"] = matrix_json(a.widths);
  if (a.shape == MembershipShape::generalized_bell) j["slopes"] = matrix_json(a.slopes);
  j["consequents"] = matrix_json(a.consequents);
  return j;
}

Anfis anfis_from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "not a JSON object");
  const JsonReader in{j, source};
  if (!in.at("format").is_string() || in.at("format").get<std::string>() != "mpmplan-anfis")
    in.fail("format", "expected \"mpmplan-anfis\"");
  // Compared as JSON numbers: get<int>() would wrap 4294967297 to 1.
  if (!in.at("version").is_number_integer() || in.at("version") != 1) in.fail("version", "expected 1");
  auto count = [&in](const std::string& key) {
    const nlohmann::json& v = in.at(key);
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 1000000)
      in.fail(key, "expected a positive integer");
    return static_cast<Eigen::Index>(v.get<long long>());
  };
  Anfis a;
  const nlohmann::json& shape = in.at("shape");
  if (shape == "gaussian")
    a.shape = MembershipShape::gaussian;
  else if (shape == "generalized_bell")
    a.shape = MembershipShape::generalized_bell;
  else
    in.fail("shape", "expected \"gaussian\" or \"generalized_bell\"");
  const Eigen::Index n = count("inputs"), O = count("outputs"), R = count("rules");
  a.input_names = in.names("input_names", n);
  a.output_names = in.names("output_names", O);
  a.input_offset = in.vector("input_offset", n);
  a.input_scale = in.vector("input_scale", n);
  a.output_offset = in.vector("output_offset", O);
  a.output_scale = in.vector("output_scale", O);
  a.domain_min = in.vector("domain_min", n);
  a.domain_max = in.vector("domain_max", n);
  a.centers = in.matrix("centers", R, n);
  a.widths = in.matrix("widths", R, n);
  if (a.shape == MembershipShape::generalized_bell) a.slopes = in.matrix("slopes", R, n);
  a.consequents = in.matrix("consequents", R * (n + 1), O);
  if (!(a.input_scale.array() > 0).all()) in.fail("input_scale", "entries must be positive");
  if (!(a.output_scale.array() > 0).all()) in.fail("output_scale", "entries must be positive");
  if (!(a.widths.array() > 0).all()) in.fail("widths", "entries must be positive");
  if (a.shape == MembershipShape::generalized_bell && !(a.slopes.array() > 0).all())
    in.fail("slopes", "entries must be positive");
  if (!(a.domain_min.array() <= a.domain_max.array()).all()) in.fail("domain_max", "below domain_min");
  return a;
}

void save_anfis(const Anfis& anfis, const std::string& path) {
  write_file_atomic(path, anfis_to_json(anfis).dump(1) + "\n");
}

Anfis load_anfis(const std::string& path) {
  const std::string text = read_input_file(path, "the ANFIS model file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
  return anfis_from_json(j, path);
}

// ---------------------------------------------------------------- FLL

namespace {

std::string fll_number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// FLL names are identifiers; anything else becomes '_'.
std::string fll_name(const std::string& name, const std::string& fallback) {
  if (name.empty()) return fallback;
  std::string out;
  for (char c : name) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  if (std::isdigit(static_cast<unsigned char>(out[0]))) out = "_" + out;
  return out;
}

}  // namespace

std::string anfis_to_fll(const Anfis& a, const std::string& engine_name) {
  const int n = a.inputs(), O = a.outputs(), R = a.rules();
  const bool bell = a.shape == MembershipShape::generalized_bell;
  std::vector<std::string> in_names(static_cast<std::size_t>(n)), out_names(static_cast<std::size_t>(O));
  for (int i = 0; i < n; ++i)
    in_names[static_cast<std::size_t>(i)] =
        fll_name(i < static_cast<int>(a.input_names.size()) ? a.input_names[static_cast<std::size_t>(i)] : "",
                 "x" + std::to_string(i + 1));
  for (int o = 0; o < O; ++o)
    out_names[static_cast<std::size_t>(o)] =
        fll_name(o < static_cast<int>(a.output_names.size()) ? a.output_names[static_cast<std::size_t>(o)] : "",
                 "y" + std::to_string(o + 1));
  std::ostringstream s;
  s << "Engine: " << fll_name(engine_name, "mpmplan") << "\n";
  s << "description: ANFIS exported by mpmplan (first-order Sugeno; scaling folded in)\n";
  for (int i = 0; i < n; ++i) {
    // x = offset + scale xs, so a premise (c, w) in scaled units is (offset + scale c, scale w).
    const double off = a.input_offset[i], sc = a.input_scale[i];
    s << "InputVariable: " << in_names[static_cast<std::size_t>(i)] << "\n";
    s << "  enabled: true\n";
    s << "  range: " << fll_number(a.domain_min[i]) << " " << fll_number(a.domain_max[i]) << "\n";
    s << "  lock-range: false\n";
    for (int r = 0; r < R; ++r) {
      s << "  term: r" << r + 1 << (bell ? " Bell " : " Gaussian ") << fll_number(off + sc * a.centers(r, i)) << " "
        << fll_number(sc * a.widths(r, i));
      if (bell) s << " " << fll_number(a.slopes(r, i));
      s << "\n";
    }
  }
  for (int o = 0; o < O; ++o) {
    // y = yoff + ysc (sum_i p_i (x_i - off_i) / sc_i + p0).
    const double yoff = a.output_offset[o], ysc = a.output_scale[o];
    s << "OutputVariable: " << out_names[static_cast<std::size_t>(o)] << "\n";
    s << "  enabled: true\n";
    s << "  range: -1e300 1e300\n";  // informative only: WeightedAverage ignores it, no lock
    s << "  lock-range: false\n";
    s << "  aggregation: none\n";
    s << "  defuzzifier: WeightedAverage TakagiSugeno\n";
    s << "  default: nan\n";
    s << "  lock-previous: false\n";
    for (int r = 0; r < R; ++r) {
      s << "  term: r" << r + 1 << " Linear";
      double constant = a.consequents(r * (n + 1) + n, o);
      for (int i = 0; i < n; ++i) {
        const double p = a.consequents(r * (n + 1) + i, o);
        s << " " << fll_number(ysc * p / a.input_scale[i]);
        constant -= p * a.input_offset[i] / a.input_scale[i];
      }
      s << " " << fll_number(yoff + ysc * constant) << "\n";
    }
  }
  s << "RuleBlock: rules\n";
  s << "  enabled: true\n";
  s << "  conjunction: AlgebraicProduct\n";
  s << "  disjunction: none\n";
  s << "  implication: none\n";
  s << "  activation: General\n";
  for (int r = 0; r < R; ++r) {
    s << "  rule: if";
    for (int i = 0; i < n; ++i) s << (i ? " and " : " ") << in_names[static_cast<std::size_t>(i)] << " is r" << r + 1;
    s << " then";
    for (int o = 0; o < O; ++o) s << (o ? " and " : " ") << out_names[static_cast<std::size_t>(o)] << " is r" << r + 1;
    s << "\n";
  }
  return s.str();
}

}  // namespace mpm::learning
