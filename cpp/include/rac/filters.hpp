// rac/filters.hpp: a measurement-filter stage between the task-space sensor and the
// controller (docs/study.md, "the noise remedy"). The controller uses X only through
// e = Xd - X; with Gaussian noise on X (a camera) e is noisy and so is tau. The stage
// replaces the measured X, in place, by one of:
//
//   none           X_f = X
//   low_pass       X_f[k] = X_f[k-1] + beta (X[k] - X_f[k-1]),  beta = dt / (T + dt)
//   alpha_beta     X_p = X_f + dt V;  r = X - X_p;  X_f = X_p + a r;  V += (b / dt) r
//   complementary  X_f = FK(l, q) + r_f,  r_f = low-pass (time constant T) of X - FK(l, q)
//   complementary_ab  as complementary, r_f = alpha-beta track (gains a, b) of X - FK(l, q):
//                  no lag on a residual that changes at a constant rate
//
// The complementary filter takes the fast part of X from the joint encoders through
// forward kinematics with lengths `lengths` (nominal ones are fine: the low-passed
// residual X - FK(l, q) absorbs the kinematic error, with a lag of T on its change)
// and only the slow part from the camera, so it lags far less than a low-pass on X.
// All filters start from the first measurement (no start-up transient).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "rac/controller.hpp"
#include "rac/kinematics.hpp"

namespace rac {

enum class XFilterKind : int { none = 0, low_pass = 1, alpha_beta = 2, complementary = 3, complementary_ab = 4 };

/// Configuration of the X filter stage; validated once (Scenario::validate).
struct XFilterConfig {
  XFilterKind kind = XFilterKind::none;
  double time_constant = 0.01;     ///< T of low_pass and complementary [s]
  double alpha = 0.3;              ///< alpha_beta position gain a, in (0, 1]
  double beta = 0.05;              ///< alpha_beta velocity gain b, in (0, 2) and < 4 - 2a
  Vec2 lengths = Vec2(1.0, 1.0);   ///< complementary: l1, l2 of FK(l, q) [m]
  bool pass_x_dot = false;         ///< alpha_beta: hand its velocity estimate V to the controller as X_dot

  void validate(const std::string& where = "XFilterConfig") const {
    auto need = [&](bool ok, const char* name, const char* rule) {
      if (!ok) throw std::invalid_argument(where + "." + name + " " + rule);
    };
    const int k = static_cast<int>(kind);
    need(k >= 0 && k <= 4, "kind", "must be none, low_pass, alpha_beta, complementary or complementary_ab");
    need(std::isfinite(time_constant) && time_constant >= 0.0, "time_constant", "must be finite and >= 0");
    need(std::isfinite(alpha) && alpha > 0.0 && alpha <= 1.0, "alpha", "must be in (0, 1]");
    need(std::isfinite(beta) && beta > 0.0 && beta < 2.0 && beta < 4.0 - 2.0 * alpha, "beta",
         "must be in (0, 2) and < 4 - 2 alpha (stability of the alpha-beta filter)");
    need(all_finite(lengths) && (lengths.array() > 0.0).all(), "lengths", "must be finite and > 0");
  }
};

/// The filter's state. apply() is noexcept and allocation-free; the config is
/// assumed validated.
class XFilter {
 public:
  XFilter() = default;
  explicit XFilter(const XFilterConfig& c) noexcept : cfg_(c) {}

  bool active() const noexcept { return cfg_.kind != XFilterKind::none; }
  void reset() noexcept { started_ = false; }

  /// Filter m (taken every dt [s]); returns the filtered copy (valid until the next call).
  const Measurement& apply(const Measurement& m, double dt) noexcept {
    out_ = m;
    if (!all_finite(m.X) || !all_finite(m.q)) return out_;  // the controller flags the fault
    switch (cfg_.kind) {
      case XFilterKind::none: break;
      case XFilterKind::low_pass: {
        if (!started_) y_ = m.X;
        else y_ += (dt / (cfg_.time_constant + dt)) * (m.X - y_);
        out_.X = y_;
        break;
      }
      case XFilterKind::alpha_beta: {
        if (!started_) {
          y_ = m.X;
          v_.setZero();
        } else {
          const Vec2 xp = y_ + dt * v_;
          const Vec2 r = m.X - xp;
          y_ = xp + cfg_.alpha * r;
          v_ += (cfg_.beta / dt) * r;
        }
        out_.X = y_;
        if (cfg_.pass_x_dot) {
          out_.X_dot = v_;
          out_.has_X_dot = true;
        }
        break;
      }
      case XFilterKind::complementary: {
        const Vec2 fk = forward_kinematics(cfg_.lengths[0], cfg_.lengths[1], m.q);
        if (!started_) y_ = m.X - fk;
        else y_ += (dt / (cfg_.time_constant + dt)) * ((m.X - fk) - y_);
        out_.X = fk + y_;
        break;
      }
      case XFilterKind::complementary_ab: {
        const Vec2 fk = forward_kinematics(cfg_.lengths[0], cfg_.lengths[1], m.q);
        const Vec2 res = m.X - fk;
        if (!started_) {
          y_ = res;
          v_.setZero();
        } else {
          const Vec2 rp = y_ + dt * v_;
          const Vec2 r = res - rp;
          y_ = rp + cfg_.alpha * r;
          v_ += (cfg_.beta / dt) * r;
        }
        out_.X = fk + y_;
        break;
      }
    }
    started_ = true;
    return out_;
  }

  const XFilterConfig& config() const noexcept { return cfg_; }

 private:
  XFilterConfig cfg_;
  Vec2 y_ = Vec2::Zero(), v_ = Vec2::Zero();
  bool started_ = false;
  Measurement out_;
};

}  // namespace rac
