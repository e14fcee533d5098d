#include "densik/obstacle_map.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace densik {

OccupancyGrid::OccupancyGrid(Eigen::Vector2d origin, double resolution, int width, int height,
                             std::vector<uint8_t> cells, bool outside_occupied, double yaw)
    : origin_(origin),
      resolution_(resolution),
      width_(width),
      height_(height),
      outside_occupied_(outside_occupied),
      yaw_(yaw == 0.0 ? 0.0 : yaw),
      cells_(std::move(cells)) {
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    throw std::invalid_argument("occupancy grid: resolution must be positive and finite");
  }
  if (!origin.allFinite()) throw std::invalid_argument("occupancy grid: origin must be finite");
  if (!std::isfinite(yaw)) throw std::invalid_argument("occupancy grid: yaw must be finite");
  cos_yaw_ = std::cos(yaw);
  sin_yaw_ = std::sin(yaw);
  constexpr double kZero = 1e-15;
  if (std::abs(cos_yaw_) < kZero) {
    cos_yaw_ = 0.0;
    sin_yaw_ = sin_yaw_ > 0.0 ? 1.0 : -1.0;
  } else if (std::abs(sin_yaw_) < kZero) {
    sin_yaw_ = 0.0;
    cos_yaw_ = cos_yaw_ > 0.0 ? 1.0 : -1.0;
  }
  if (width < 0 || height < 0) {
    throw std::invalid_argument("occupancy grid: width and height must not be negative");
  }
  if (cells_.size() != static_cast<size_t>(width) * static_cast<size_t>(height)) {
    throw std::invalid_argument("occupancy grid: cells size must equal width * height");
  }
  for (uint8_t& c : cells_) c = c != 0 ? 1 : 0;
}

Eigen::Vector2i OccupancyGrid::CellOf(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d u = GridCoordinates(p);
  // Saturated to the int range: a cell index beyond it (a far point, or an origin near the
  // double range) is outside the grid either way, and the conversion would be undefined.
  auto index = [](double x) {
    const double f = std::floor(x);
    if (!(f > static_cast<double>(std::numeric_limits<int>::min()))) {
      return std::numeric_limits<int>::min();
    }
    if (!(f < static_cast<double>(std::numeric_limits<int>::max()))) {
      return std::numeric_limits<int>::max();
    }
    return static_cast<int>(f);
  };
  return {index(u.x()), index(u.y())};
}

bool OccupancyGrid::OccupiedAt(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d u = GridCoordinates(p);
  // Points far outside would overflow an int; they are outside the grid either way.
  if (!(u.x() >= 0.0 && u.y() >= 0.0 && u.x() < width_ && u.y() < height_)) {
    return outside_occupied_;
  }
  return Occupied(static_cast<int>(u.x()), static_cast<int>(u.y()));
}

Eigen::Vector2d OccupancyGrid::CellCenter(int ix, int iy) const {
  const Eigen::Vector2d u = resolution_ * Eigen::Vector2d(ix + 0.5, iy + 0.5);
  if (yaw_ == 0.0) return origin_ + u;
  return origin_ +
         Eigen::Vector2d(cos_yaw_ * u.x() - sin_yaw_ * u.y(), sin_yaw_ * u.x() + cos_yaw_ * u.y());
}

int64_t OccupancyGrid::CountOccupied() const {
  int64_t n = 0;
  for (uint8_t c : cells_) n += c;
  return n;
}

namespace {
template <typename T>
void AppendLittleEndian(std::vector<uint8_t>& out, T value) {
  static_assert(std::endian::native == std::endian::little, "big-endian hosts need a swap here");
  const size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &value, sizeof(T));
}
}  // namespace

std::vector<uint8_t> CanonicalGridBytes(double origin_x, double origin_y, double resolution,
                                        uint32_t width, uint32_t height,
                                        std::span<const uint8_t> cells, double yaw) {
  constexpr std::string_view kTag = "densik.v1.OccupancyGrid\n";
  std::vector<uint8_t> out(kTag.begin(), kTag.end());
  out.reserve(kTag.size() + 3 * sizeof(double) + 2 * sizeof(uint32_t) + cells.size());
  for (double v : {origin_x, origin_y, resolution}) AppendLittleEndian(out, v == 0.0 ? 0.0 : v);
  AppendLittleEndian(out, width);
  AppendLittleEndian(out, height);
  for (uint8_t cell : cells) out.push_back(cell != 0 ? 1 : 0);
  if (yaw != 0.0) AppendLittleEndian(out, yaw);
  return out;
}

std::vector<uint8_t> CanonicalGridBytes(const OccupancyGrid& grid) {
  return CanonicalGridBytes(grid.origin().x(), grid.origin().y(), grid.resolution(),
                            static_cast<uint32_t>(grid.width()),
                            static_cast<uint32_t>(grid.height()), grid.cells(), grid.yaw());
}

OccupancyGrid RasterizeCircles(std::span<const Circle> circles, Eigen::Vector2d origin,
                               double resolution, int width, int height) {
  if (width < 0 || height < 0) {
    throw std::invalid_argument("rasterize: width and height must not be negative");
  }
  std::vector<uint8_t> cells(static_cast<size_t>(width) * static_cast<size_t>(height), 0);
  OccupancyGrid frame(origin, resolution, 0, 0, {});  // validates origin and resolution
  for (int iy = 0; iy < height; ++iy) {
    for (int ix = 0; ix < width; ++ix) {
      const Eigen::Vector2d c = origin + resolution * Eigen::Vector2d(ix + 0.5, iy + 0.5);
      for (const Circle& circle : circles) {
        if ((c - circle.center).squaredNorm() < circle.radius * circle.radius) {
          cells[static_cast<size_t>(iy) * width + ix] = 1;
          break;
        }
      }
    }
  }
  return OccupancyGrid(origin, resolution, width, height, std::move(cells));
}

namespace {
// SplitMix64: tiny, well-mixed and identical everywhere (std distributions are not).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(Next() >> 11) * 0x1.0p-53;
  }

 private:
  uint64_t state_;
};
}  // namespace

std::vector<Circle> RandomCircleField(uint64_t seed, const CircleFieldSpec& spec) {
  if (spec.min_circles < 0 || spec.max_circles < spec.min_circles) {
    throw std::invalid_argument("circle field: bad circle count range");
  }
  SplitMix64 rng(seed);
  const int count =
      spec.min_circles +
      static_cast<int>(rng.Next() % static_cast<uint64_t>(spec.max_circles - spec.min_circles + 1));
  std::vector<Circle> circles;
  // Rejection sampling of the keep-out rule, bounded so a bad spec cannot loop forever.
  for (int attempts = 0; static_cast<int>(circles.size()) < count && attempts < 100000;
       ++attempts) {
    Circle c;
    c.center = {rng.Uniform(spec.min_center.x(), spec.max_center.x()),
                rng.Uniform(spec.min_center.y(), spec.max_center.y())};
    c.radius = rng.Uniform(spec.min_radius, spec.max_radius);
    if ((c.center - spec.keep_out_point).norm() - c.radius < spec.keep_out_clearance) continue;
    circles.push_back(c);
  }
  return circles;
}

}  // namespace densik
