// rac/path.hpp: desired task-space paths with analytic Xd, Xd_dot, Xd_ddot (the
// reference of eqs. 11-13). The paper gives none; docs/errata.md, C10 fixes the circle.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "rac/types.hpp"

namespace rac {

/// The reference at one instant: Xd [m], Xd_dot [m/s], Xd_ddot [m/s^2].
struct Reference {
  Vec2 Xd = Vec2::Zero();
  Vec2 Xd_dot = Vec2::Zero();
  Vec2 Xd_ddot = Vec2::Zero();
};

enum class PathKind : int { circle = 0, lissajous = 1, point_to_point = 2, circle_multisine = 3 };

/// One path description; `kind` selects which fields apply.
///  - circle:         Xd = centre + radius [cos(w t + phase), sin(w t + phase)], w = omega
///  - lissajous:      Xd_i = centre_i + amplitude_i sin(frequency_i t + phase_i)
///  - point_to_point: quintic (zero velocity and acceleration at both ends) from
///                    start to goal over `duration`, then holds the goal.
///  - circle_multisine: the circle plus a multi-sine that excites the parameters
///                    (identification, docs/adaptation.md):
///                    Xd += sum_j [ms_amplitude_x_j sin(w_j t), ms_amplitude_y_j cos(w_j t)],
///                    w_j = ms_frequency_j [rad/s], j = 0..3 (amplitude 0 drops a term)
struct Path {
  PathKind kind = PathKind::circle;
  Vec2 centre = Vec2(1.0, 1.0);
  double radius = 0.2;
  double omega = 1.0;
  double phase = 0.0;
  Vec2 amplitude = Vec2(0.2, 0.1);
  Vec2 frequency = Vec2(1.0, 2.0);
  Vec2 phases = Vec2::Zero();
  Vec2 start = Vec2(1.2, 1.0);
  Vec2 goal = Vec2(1.0, 1.2);
  double duration = 2.0;
  Eigen::Vector4d ms_frequency = Eigen::Vector4d(1.7, 2.9, 4.3, 6.1);  ///< circle_multisine [rad/s]
  Eigen::Vector4d ms_amplitude_x = Eigen::Vector4d::Zero();           ///< circle_multisine [m]
  Eigen::Vector4d ms_amplitude_y = Eigen::Vector4d::Zero();           ///< circle_multisine [m]

  static Path circle(const Vec2& centre, double radius, double omega, double phase = 0.0) {
    Path p;
    p.kind = PathKind::circle;
    p.centre = centre;
    p.radius = radius;
    p.omega = omega;
    p.phase = phase;
    return p;
  }
  static Path lissajous(const Vec2& centre, const Vec2& amplitude, const Vec2& frequency,
                        const Vec2& phases = Vec2::Zero()) {
    Path p;
    p.kind = PathKind::lissajous;
    p.centre = centre;
    p.amplitude = amplitude;
    p.frequency = frequency;
    p.phases = phases;
    return p;
  }
  /// The circle plus a multi-sine (kind circle_multisine).
  static Path circle_multisine(const Vec2& centre, double radius, double omega, const Eigen::Vector4d& frequency,
                               const Eigen::Vector4d& amplitude_x, const Eigen::Vector4d& amplitude_y) {
    Path p = circle(centre, radius, omega);
    p.kind = PathKind::circle_multisine;
    p.ms_frequency = frequency;
    p.ms_amplitude_x = amplitude_x;
    p.ms_amplitude_y = amplitude_y;
    return p;
  }
  /// rac's exciting path: the paper's circle (centre (1, 1) m, radius 0.2 m, 1 rad/s)
  /// plus four sines at 1.7, 2.9, 4.3, 6.1 rad/s (incommensurate with the circle and
  /// each other) of 80, 60, 40, 25 mm in x and y: elbow angle, joint speeds and
  /// accelerations all vary, so every base parameter and joint term is excited;
  /// |X| stays within [1.0, 1.85] m (inside the reach, away from the q2 = 0 singularity).
  static Path exciting() {
    return circle_multisine(Vec2(1.0, 1.0), 0.2, 1.0, Eigen::Vector4d(1.7, 2.9, 4.3, 6.1),
                            Eigen::Vector4d(0.08, 0.06, 0.04, 0.025), Eigen::Vector4d(0.08, 0.06, 0.04, 0.025));
  }
  static Path point_to_point(const Vec2& start, const Vec2& goal, double duration) {
    Path p;
    p.kind = PathKind::point_to_point;
    p.start = start;
    p.goal = goal;
    p.duration = duration;
    return p;
  }

  void validate(const std::string& where = "Path") const {
    auto need = [&](bool ok, const char* name, const char* rule) {
      if (!ok) throw std::invalid_argument(where + "." + name + " " + rule);
    };
    need(kind == PathKind::circle || kind == PathKind::lissajous || kind == PathKind::point_to_point ||
             kind == PathKind::circle_multisine,
         "kind", "must be circle, lissajous, point_to_point or circle_multisine");
    need(ms_frequency.allFinite(), "ms_frequency", "must be finite");
    need(ms_amplitude_x.allFinite(), "ms_amplitude_x", "must be finite");
    need(ms_amplitude_y.allFinite(), "ms_amplitude_y", "must be finite");
    need(all_finite(centre), "centre", "must be finite");
    need(std::isfinite(radius) && radius >= 0.0, "radius", "must be finite and >= 0");
    need(std::isfinite(omega), "omega", "must be finite");
    need(std::isfinite(phase), "phase", "must be finite");
    need(all_finite(amplitude), "amplitude", "must be finite");
    need(all_finite(frequency), "frequency", "must be finite");
    need(all_finite(phases), "phases", "must be finite");
    need(all_finite(start), "start", "must be finite");
    need(all_finite(goal), "goal", "must be finite");
    need(std::isfinite(duration) && duration > 0.0, "duration", "must be finite and > 0");
  }

  /// Evaluate the path at time t [s].
  Reference operator()(double t) const noexcept {
    Reference r;
    switch (kind) {
      case PathKind::circle:
      case PathKind::circle_multisine: {
        const double a = omega * t + phase, c = std::cos(a), s = std::sin(a);
        r.Xd = centre + radius * Vec2(c, s);
        r.Xd_dot = radius * omega * Vec2(-s, c);
        r.Xd_ddot = -radius * omega * omega * Vec2(c, s);
        if (kind == PathKind::circle_multisine) {
          for (int j = 0; j < 4; ++j) {
            const double w = ms_frequency[j], ax = ms_amplitude_x[j], ay = ms_amplitude_y[j];
            if (ax == 0.0 && ay == 0.0) continue;
            const double sj = std::sin(w * t), cj = std::cos(w * t);
            r.Xd += Vec2(ax * sj, ay * cj);
            r.Xd_dot += w * Vec2(ax * cj, -ay * sj);
            r.Xd_ddot -= w * w * Vec2(ax * sj, ay * cj);
          }
        }
        break;
      }
      case PathKind::lissajous: {
        for (int i = 0; i < 2; ++i) {
          const double w = frequency[i], a = w * t + phases[i], s = std::sin(a), c = std::cos(a);
          r.Xd[i] = centre[i] + amplitude[i] * s;
          r.Xd_dot[i] = amplitude[i] * w * c;
          r.Xd_ddot[i] = -amplitude[i] * w * w * s;
        }
        break;
      }
      case PathKind::point_to_point: {
        const double tau = t <= 0.0 ? 0.0 : (t >= duration ? 1.0 : t / duration);
        const double s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        const bool moving = t > 0.0 && t < duration;
        const double ds = moving ? 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration : 0.0;
        const double dds = moving ? 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration) : 0.0;
        const Vec2 d = goal - start;
        r.Xd = start + s * d;
        r.Xd_dot = ds * d;
        r.Xd_ddot = dds * d;
        break;
      }
    }
    return r;
  }
};

}  // namespace rac
