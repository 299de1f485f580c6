#include "control/awpi_controller.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace mao::control {

const char* to_string(Discretisation d) noexcept {
  switch (d) {
    case Discretisation::kExactZoh: return "exact-zoh";
    case Discretisation::kForwardEuler: return "forward-euler";
  }
  return "unknown";
}

const char* to_string(StepStatus s) noexcept {
  switch (s) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kHeld: return "held";
    case StepStatus::kRejectedInput: return "rejected-input";
    case StepStatus::kRejectedInterval: return "rejected-interval";
  }
  return "unknown";
}

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

std::string axis_value(const char* name, Eigen::Index axis, double value) {
  std::ostringstream s;
  s << name << "[" << axis << "] = " << value;
  return s.str();
}

// Time for d(t) = d0 (1 - c phi(t)) + xi phi(t), phi(t) = (1 - e^{-ct})/c, to
// reach zero from d0 != 0 when it moves towards zero (sign(xi) = -sign(d0)).
double time_to_boundary(double d0, double xi, double c) noexcept {
  if (c > 0.0) return std::log1p(-d0 * c / xi) / c;
  return -d0 / xi;
}

// phi(t) = (1 - e^{-ct}) / c, the saturated region's integral of e^{-cs}.
double saturated_phi(double c, double t) noexcept { return c > 0.0 ? -std::expm1(-c * t) / c : t; }

}  // namespace

double advance_integrator_exact(double v, double xi, double h, double ki, double kp, double ka,
                                double u_bar) noexcept {
  return advance_integrator_exact(v, xi, h, ki, kp, ka, u_bar, saturated_phi(ki * ka, h));
}

double advance_integrator_exact(double v, double xi, double h, double ki, double kp, double ka,
                                double u_bar, double phi_h) noexcept {
  // u_tilde = -ki v - kp xi leaves [-u_bar, u_bar] when v crosses
  //   v_hi = -(u_bar + kp xi)/ki  (below it u = +u_bar) or
  //   v_lo =  (u_bar - kp xi)/ki  (above it u = -u_bar).
  // In a saturated region, with d = v - v_boundary, dd/dt = xi - c d, c = ki ka.
  const double v_hi = -(u_bar + kp * xi) / ki;
  const double v_lo = (u_bar - kp * xi) / ki;
  const double c = ki * ka;
  double remaining = h;
  // At most three regions in one interval (high -> linear -> low or reverse).
  for (int region_change = 0; region_change < 4 && remaining > 0.0; ++region_change) {
    const bool in_high = v < v_hi || (v == v_hi && xi < 0.0);
    const bool in_low = v > v_lo || (v == v_lo && xi > 0.0);
    if (in_high || in_low) {
      const double boundary = in_high ? v_hi : v_lo;
      const double d0 = v - boundary;
      const bool moves_out = in_high ? xi > 0.0 : xi < 0.0;
      if (moves_out) {
        const double t_exit = time_to_boundary(d0, xi, c);
        if (t_exit < remaining) {
          v = boundary;
          remaining -= t_exit;
          continue;
        }
      }
      // phi for the whole interval is precomputed: the common case costs no exp.
      const double phi = remaining == h ? phi_h : saturated_phi(c, remaining);
      return boundary + d0 * (1.0 - c * phi) + xi * phi;
    }
    // Linear region: dv/dt = xi.
    if (xi == 0.0) return v;
    const double target = xi > 0.0 ? v_lo : v_hi;
    const double t_hit = (target - v) / xi;
    if (t_hit >= remaining) return v + xi * remaining;
    v = target;
    remaining -= t_hit;
  }
  return v;
}

AwpiGains AwpiController::validated_gains(const AwpiGains& gains, Eigen::Index n) {
  auto check_size = [n](const Eigen::VectorXd& g, const char* name) {
    if (g.size() != n) {
      std::ostringstream s;
      s << name << " has " << g.size() << " entries, expected one per axis (" << n << ")";
      fail(s.str());
    }
  };
  check_size(gains.integral, "integral gain k_i");
  check_size(gains.proportional, "proportional gain k_p");
  AwpiGains out = gains;
  if (out.anti_windup.size() == 0) {
    out.anti_windup.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!(gains.proportional(i) > 0.0)) {
        fail(axis_value("anti-windup gain k_a defaults to 1/k_p, but k_p", i,
                        gains.proportional(i)) +
             ": give k_a explicitly or a positive k_p");
      }
      out.anti_windup(i) = 1.0 / gains.proportional(i);
    }
  }
  check_size(out.anti_windup, "anti-windup gain k_a");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(out.integral(i)) || !(out.integral(i) > 0.0)) {
      fail(axis_value("integral gain k_i", i, out.integral(i)) + ": must be finite and > 0");
    }
    if (!std::isfinite(out.proportional(i)) || out.proportional(i) < 0.0) {
      fail(axis_value("proportional gain k_p", i, out.proportional(i)) +
           ": must be finite and >= 0");
    }
    if (!std::isfinite(out.anti_windup(i)) || out.anti_windup(i) < 0.0) {
      fail(axis_value("anti-windup gain k_a", i, out.anti_windup(i)) +
           ": must be finite and >= 0");
    }
  }
  return out;
}

AwpiController::AwpiController(const AwpiConfig& config)
    : m_(config.measurement_matrix.rows()),
      n_(config.measurement_matrix.cols()),
      measurement_matrix_(config.measurement_matrix),
      pinv_(require_full_column_rank(config.measurement_matrix)),
      pinv_row_major_(pinv_.pinv),
      used_(Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(m_, true)),
      gains_(validated_gains(config.gains, n_)),
      saturation_limit_(config.saturation_limit),
      discretisation_(config.discretisation) {
  if (saturation_limit_.size() != n_) {
    std::ostringstream s;
    s << "saturation limit u_bar has " << saturation_limit_.size()
      << " entries, expected one per axis (" << n_ << ")";
    fail(s.str());
  }
  for (Eigen::Index i = 0; i < n_; ++i) {
    if (std::isnan(saturation_limit_(i)) || !(saturation_limit_(i) > 0.0)) {
      fail(axis_value("saturation limit u_bar", i, saturation_limit_(i)) + ": must be > 0");
    }
  }
  result_.q_hat = Eigen::VectorXd::Zero(m_);
  result_.xi_hat = Eigen::VectorXd::Zero(n_);
  result_.v = Eigen::VectorXd::Zero(n_);
  result_.u_tilde = Eigen::VectorXd::Zero(n_);
  result_.u = Eigen::VectorXd::Zero(n_);
  result_.saturation = Eigen::VectorXi::Zero(n_);
  v_ = Eigen::VectorXd::Zero(n_);
  phi_ = Eigen::VectorXd::Zero(n_);
  xi_prev_ = Eigen::VectorXd::Zero(n_);
  u_tilde_prev_ = Eigen::VectorXd::Zero(n_);
  u_prev_ = Eigen::VectorXd::Zero(n_);
  residual_ = Eigen::VectorXd::Zero(m_);
  q_corrected_ = Eigen::VectorXd::Zero(m_);
  track_u_ = Eigen::VectorXd::Zero(n_);
}

bool AwpiController::use_radiators(const Eigen::Matrix<bool, Eigen::Dynamic, 1>& used) {
  if (used.size() != m_) {
    std::ostringstream s;
    s << "radiator set has " << used.size() << " entries, expected one per radiator (" << m_ << ")";
    fail(s.str());
  }
  if (used == used_) return true;
  if (used.all()) {
    pinv_row_major_ = pinv_.pinv;
    used_ = used;
    used_all_ = true;
    return true;
  }
  Eigen::MatrixXd restricted = measurement_matrix_;
  for (Eigen::Index j = 0; j < m_; ++j) {
    if (!used(j)) restricted.row(j).setZero();
  }
  const PseudoInverse p = compute_pseudo_inverse(restricted);
  if (p.rank < n_) return false;
  pinv_row_major_ = p.pinv;
  for (Eigen::Index j = 0; j < m_; ++j) {
    if (!used(j)) pinv_row_major_.col(j).setZero();  // exactly: no trace of an unused radiator
  }
  used_ = used;
  used_all_ = false;
  return true;
}

// The hot path works on raw arrays in plain loops: for m, n of a few, Eigen's
// dynamic-size product dispatch costs more than the arithmetic.
const AwpiStepResult& AwpiController::step(const Eigen::Ref<const Eigen::VectorXd>& y,
                                           const Eigen::Ref<const Eigen::VectorXd>& g,
                                           double interval_s) noexcept {
  if (y.size() != m_ || g.size() != m_) {
    result_.status = StepStatus::kRejectedInput;
    return result_;
  }
  const double* y_data = y.data();
  const double* g_data = g.data();
  bool finite = true;
  for (Eigen::Index j = 0; j < m_; ++j) {
    finite &= std::isfinite(y_data[j]) & std::isfinite(g_data[j]);
  }
  if (!finite) {
    result_.status = StepStatus::kRejectedInput;
    return result_;
  }
  if (!std::isfinite(interval_s) || interval_s < 0.0) {
    result_.status = StepStatus::kRejectedInterval;
    return result_;
  }

  double* q = result_.q_hat.data();
  for (Eigen::Index j = 0; j < m_; ++j) q[j] = y_data[j] - g_data[j];

  const double* ki = gains_.integral.data();
  const double* kp = gains_.proportional.data();
  const double* ka = gains_.anti_windup.data();
  const double* limit = saturation_limit_.data();
  const double* pinv = pinv_row_major_.data();
  double* xi = result_.xi_hat.data();
  double* v = v_.data();
  double* ut = result_.u_tilde.data();
  double* u = result_.u.data();
  int* sat = result_.saturation.data();
  double* xi_prev = xi_prev_.data();
  double* ut_prev = u_tilde_prev_.data();
  double* u_prev = u_prev_.data();

  // Degraded mode, bumpless: with every radiator, remember the part of q_hat
  // that no drive position explains, r = (I - Pi) q_hat = q_hat - M xi_hat;
  // with a subset S, estimate from q_hat - r instead of q_hat, so that r does
  // not leak into xi_hat through M_S^+ (for the same w, M_S^+ (Pi q_hat)_S =
  // xi_hat of the full set exactly, since M_S has full column rank).
  const bool all_used = used_all_;
  const double* q_est = q;
  if (!all_used) {
    double* qc = q_corrected_.data();
    const double* r = residual_.data();
    for (Eigen::Index j = 0; j < m_; ++j) qc[j] = q[j] - r[j];
    q_est = qc;
  }
  const bool tracking = track_pending_ && !holding_;
  const bool integrate = !holding_ && have_previous_ && interval_s > 0.0 && !tracking;
  const bool euler = discretisation_ == Discretisation::kForwardEuler;
  for (Eigen::Index i = 0; i < n_; ++i) {
    const double* row = pinv + i * m_;
    double xi_i = 0.0;
    for (Eigen::Index j = 0; j < m_; ++j) xi_i += row[j] * q_est[j];
    xi[i] = xi_i;
    if (tracking) {
      // Bumpless start: the integrator that makes u_tilde equal the drive's
      // position now, v = -K_i^-1 (u_now + K_p xi_hat).
      v[i] = -(track_u_(i) + kp[i] * xi_i) / ki[i];
    } else if (integrate) {
      if (euler) {
        v[i] += interval_s * (xi_prev[i] + ka[i] * (ut_prev[i] - u_prev[i]));
      } else {
        if (interval_s != phi_interval_s_) {
          for (Eigen::Index k = 0; k < n_; ++k) phi_(k) = saturated_phi(ki[k] * ka[k], interval_s);
          phi_interval_s_ = interval_s;
        }
        v[i] = advance_integrator_exact(v[i], xi_prev[i], interval_s, ki[i], kp[i], ka[i], limit[i],
                                        phi_(i));
      }
    }
    ut[i] = -ki[i] * v[i] - kp[i] * xi_i;
    if (holding_) continue;  // the held command and its flags stay as they were
    if (ut[i] > limit[i]) {
      u[i] = limit[i];
      sat[i] = 1;
    } else if (ut[i] < -limit[i]) {
      u[i] = -limit[i];
      sat[i] = -1;
    } else {
      u[i] = ut[i];
      sat[i] = 0;
    }
    xi_prev[i] = xi_i;
    ut_prev[i] = ut[i];
    u_prev[i] = u[i];
  }
  if (all_used) {
    const double* mm = measurement_matrix_.data();  // column-major m x n
    double* r = residual_.data();
    for (Eigen::Index j = 0; j < m_; ++j) {
      double fitted = 0.0;
      for (Eigen::Index i = 0; i < n_; ++i) fitted += mm[j + i * m_] * xi[i];
      r[j] = q[j] - fitted;
    }
  }
  if (tracking) track_pending_ = false;
  result_.v = v_;
  result_.interval_s = holding_ ? interval_s : (have_previous_ && !tracking ? interval_s : 0.0);
  result_.status = holding_ ? StepStatus::kHeld : StepStatus::kOk;
  if (!holding_) have_previous_ = true;
  return result_;
}

void AwpiController::reset() noexcept {
  v_.setZero();
  xi_prev_.setZero();
  u_tilde_prev_.setZero();
  u_prev_.setZero();
  result_.q_hat.setZero();
  result_.xi_hat.setZero();
  result_.v.setZero();
  result_.u_tilde.setZero();
  result_.u.setZero();
  result_.saturation.setZero();
  result_.status = StepStatus::kOk;
  result_.interval_s = 0.0;
  have_previous_ = false;
  holding_ = false;
  track_pending_ = false;
  residual_.setZero();
}

void AwpiController::hold() noexcept {
  holding_ = true;
  have_previous_ = false;
}

void AwpiController::release() noexcept { holding_ = false; }

void AwpiController::set_gains(const AwpiGains& gains) {
  AwpiGains next = validated_gains(gains, n_);
  // Keep u_tilde = -K_i v - K_p xi continuous for the last xi_hat.
  const Eigen::VectorXd& xi = result_.xi_hat;
  v_ = (gains_.integral.cwiseProduct(v_) +
        (gains_.proportional - next.proportional).cwiseProduct(xi))
           .cwiseQuotient(next.integral);
  gains_ = std::move(next);
  phi_interval_s_ = -1.0;  // phi depends on k_i k_a
  result_.v = v_;
  // The forward-Euler term uses the previous u_tilde, unchanged by design.
}

void AwpiController::track(const Eigen::Ref<const Eigen::VectorXd>& u_now) {
  if (u_now.size() != n_ || !u_now.allFinite()) {
    std::ostringstream s;
    s << "drive position to start from has " << u_now.size() << " entries (expected " << n_
      << ") or a non-finite value";
    fail(s.str());
  }
  track_u_ = u_now;
  track_pending_ = true;
}

void AwpiController::set_integrator(const Eigen::Ref<const Eigen::VectorXd>& v) {
  if (v.size() != n_ || !v.allFinite()) {
    std::ostringstream s;
    s << "integrator state has " << v.size() << " entries (expected " << n_
      << ") or a non-finite value";
    fail(s.str());
  }
  v_ = v;
  result_.v = v_;
}

}  // namespace mao::control
