// Independent reference geometry for the tests: forward kinematics by plain angle accumulation
// and the edge rule by segment-versus-open-square clipping. Nothing here calls densik, so that
// the tests compare the library against a second implementation instead of against itself.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace densik::test {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDegree = std::numbers::pi / 180.0;

/// Joint angle of state s of a paper module: (s - 2) * 18 degrees.
inline double PaperAngle(int s) { return (s - 2) * 18.0 * kDegree; }

/// Angle difference wrapped to [-pi, pi] (the end points agree up to the sign, which does not
/// matter for squared errors).
inline double WrapDifference(double a) { return std::remainder(a, 2.0 * kPi); }

/// One revolute joint: rotate by `angle`, then move `length` along the new x axis.
struct Joint {
  double angle = 0.0;
  double length = 1.0;
};

/// A planar frame with an unwrapped orientation.
struct Frame {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

/// Distal frames of a revolute chain, base first, by accumulating angles and summing
/// length * (cos, sin) of the running angle.
inline std::vector<Frame> ChainFrames(std::span<const Joint> joints, Frame base = {}) {
  std::vector<Frame> frames;
  frames.reserve(joints.size());
  Frame f = base;
  for (const Joint& j : joints) {
    f.theta += j.angle;
    f.x += j.length * std::cos(f.theta);
    f.y += j.length * std::sin(f.theta);
    frames.push_back(f);
  }
  return frames;
}

/// Joints of the paper manipulator for the given state indices.
inline std::vector<Joint> PaperJoints(std::span<const int> states) {
  std::vector<Joint> joints;
  for (int s : states) joints.push_back({PaperAngle(s), 1.0});
  return joints;
}

/// Whether the segment a + t (b - a), t in [0, 1], meets the open box (lo, hi) (Liang-Barsky
/// with strict inequalities: touching an edge or a corner does not count).
inline bool SegmentMeetsOpenBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  double t_lo = -std::numeric_limits<double>::infinity();
  double t_hi = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 2; ++k) {
    const double d = b[k] - a[k];
    if (d == 0.0) {
      if (!(lo[k] < a[k] && a[k] < hi[k])) return false;
      continue;
    }
    double t1 = (lo[k] - a[k]) / d;
    double t2 = (hi[k] - a[k]) / d;
    if (t1 > t2) std::swap(t1, t2);
    t_lo = std::max(t_lo, t1);
    t_hi = std::min(t_hi, t2);
  }
  // The open interval (t_lo, t_hi) must meet the closed interval [0, 1].
  return t_lo < t_hi && t_lo < 1.0 && t_hi > 0.0;
}

/// A plain copy of an occupancy grid's data, queried without the library.
struct ReferenceGrid {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double resolution = 1.0;
  int width = 0;
  int height = 0;
  std::vector<uint8_t> cells;  // row-major, index = ix + iy * width, non-zero = occupied
  bool outside_occupied = false;

  bool Occupied(int ix, int iy) const {
    if (ix < 0 || iy < 0 || ix >= width || iy >= height) return outside_occupied;
    return cells[static_cast<size_t>(iy) * static_cast<size_t>(width) + ix] != 0;
  }
  /// Position in cell units (cell (i, j) is the open square (i, i + 1) x (j, j + 1)).
  /// Coordinates within 1e-9 cells of a grid line are put on it, as collision.h documents, so
  /// that poses computed in floating point (a straight arm along a grid line) are judged by
  /// their exact values.
  Eigen::Vector2d ToCells(const Eigen::Vector2d& p) const {
    Eigen::Vector2d u = (p - origin) / resolution;
    for (int k = 0; k < 2; ++k) {
      if (std::abs(u[k] - std::round(u[k])) < 1e-9) u[k] = std::round(u[k]);
    }
    return u;
  }
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d u = ToCells(p);
    return {static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y()))};
  }

  /// Every cell (inside the grid or, with `include_outside`, beyond it) whose open interior
  /// the segment a-b (world) enters, found by testing each cell of its bounding box. Ordered by
  /// column, then row.
  std::vector<Eigen::Vector2i> CellsEntered(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                            bool include_outside = false) const {
    const Eigen::Vector2d ua = ToCells(a), ub = ToCells(b);
    const int i0 = static_cast<int>(std::floor(std::min(ua.x(), ub.x()))) - 1;
    const int i1 = static_cast<int>(std::floor(std::max(ua.x(), ub.x()))) + 1;
    const int j0 = static_cast<int>(std::floor(std::min(ua.y(), ub.y()))) - 1;
    const int j1 = static_cast<int>(std::floor(std::max(ua.y(), ub.y()))) + 1;
    std::vector<Eigen::Vector2i> out;
    for (int i = i0; i <= i1; ++i) {
      for (int j = j0; j <= j1; ++j) {
        const bool inside = i >= 0 && j >= 0 && i < width && j < height;
        if (!inside && !include_outside) continue;
        if (SegmentMeetsOpenBox(ua, ub, Eigen::Vector2d(i, j), Eigen::Vector2d(i + 1, j + 1))) {
          out.emplace_back(i, j);
        }
      }
    }
    return out;
  }

  /// The edge rule: the segment enters the open interior of an occupied cell (cells beyond the
  /// grid are occupied when `outside_occupied`).
  bool SegmentCollides(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    for (const Eigen::Vector2i& c : CellsEntered(a, b, outside_occupied)) {
      if (Occupied(c.x(), c.y())) return true;
    }
    return false;
  }

  /// Index of the first body (segment from frame k-1's origin to frame k's, the base at
  /// `base`) that collides, or -1.
  int FirstCollidingBody(const Eigen::Vector2d& base, std::span<const Frame> frames) const {
    Eigen::Vector2d proximal = base;
    for (size_t k = 0; k < frames.size(); ++k) {
      const Eigen::Vector2d distal(frames[k].x, frames[k].y);
      if (SegmentCollides(proximal, distal)) return static_cast<int>(k);
      proximal = distal;
    }
    return -1;
  }
};

}  // namespace densik::test
