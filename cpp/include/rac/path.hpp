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

enum class PathKind : int { circle = 0, lissajous = 1, point_to_point = 2 };

/// One path description; `kind` selects which fields apply.
///  - circle:         Xd = centre + radius [cos(w t + phase), sin(w t + phase)], w = omega
///  - lissajous:      Xd_i = centre_i + amplitude_i sin(frequency_i t + phase_i)
///  - point_to_point: quintic (zero velocity and acceleration at both ends) from
///                    start to goal over `duration`, then holds the goal.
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
    need(kind == PathKind::circle || kind == PathKind::lissajous || kind == PathKind::point_to_point, "kind",
         "must be circle, lissajous or point_to_point");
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
      case PathKind::circle: {
        const double a = omega * t + phase, c = std::cos(a), s = std::sin(a);
        r.Xd = centre + radius * Vec2(c, s);
        r.Xd_dot = radius * omega * Vec2(-s, c);
        r.Xd_ddot = -radius * omega * omega * Vec2(c, s);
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
