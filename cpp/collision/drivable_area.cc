#include "collision/drivable_area.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace sng::collision {
namespace {

// On-segment test tolerance [m]: a point this close to an edge counts as on the boundary.
constexpr double kBoundaryToleranceM = 1e-9;

bool OnSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 == 0.0) return (p - a).norm() <= kBoundaryToleranceM;
  const double u = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (a + u * ab - p).norm() <= kBoundaryToleranceM;
}

// Even-odd crossing test with the boundary counted as inside.
bool InPolygon(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly) {
  bool inside = false;
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if (OnSegment(p, a, b)) return true;
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x_cross = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x_cross) inside = !inside;
    }
  }
  return inside;
}

}  // namespace

DrivableArea::DrivableArea(std::vector<std::vector<Eigen::Vector2d>> polygons)
    : polygons_(std::move(polygons)) {
  bounds_.reserve(polygons_.size());
  for (size_t i = 0; i < polygons_.size(); ++i) {
    auto& poly = polygons_[i];
    for (size_t k = 0; k < poly.size(); ++k) {
      if (!poly[k].allFinite()) {
        std::ostringstream msg;
        msg << "polygons[" << i << "][" << k << "] must be finite, got (" << poly[k].x() << ", "
            << poly[k].y() << ")";
        throw std::invalid_argument(msg.str());
      }
    }
    if (poly.size() >= 2 && poly.front() == poly.back()) poly.pop_back();
    if (poly.size() < 3) {
      std::ostringstream msg;
      msg << "polygons[" << i << "] must have at least 3 distinct vertices, got " << poly.size();
      throw std::invalid_argument(msg.str());
    }
    Eigen::Vector4d b(poly[0].x(), poly[0].y(), poly[0].x(), poly[0].y());
    for (const auto& v : poly) {
      b[0] = std::min(b[0], v.x());
      b[1] = std::min(b[1], v.y());
      b[2] = std::max(b[2], v.x());
      b[3] = std::max(b[3], v.y());
    }
    bounds_.push_back(b);
  }
}

bool DrivableArea::ContainsUnchecked(const Eigen::Vector2d& p) const {
  for (size_t i = 0; i < polygons_.size(); ++i) {
    const Eigen::Vector4d& b = bounds_[i];
    if (p.x() < b[0] - kBoundaryToleranceM || p.y() < b[1] - kBoundaryToleranceM ||
        p.x() > b[2] + kBoundaryToleranceM || p.y() > b[3] + kBoundaryToleranceM) {
      continue;
    }
    if (InPolygon(p, polygons_[i])) return true;
  }
  return false;
}

bool DrivableArea::Contains(const Eigen::Vector2d& point) const {
  if (!point.allFinite()) {
    std::ostringstream msg;
    msg << "point must be finite, got (" << point.x() << ", " << point.y() << ")";
    throw std::invalid_argument(msg.str());
  }
  return ContainsUnchecked(point);
}

std::array<bool, 4> DrivableArea::CornersInside(const Box2& box) const {
  ValidateBox(box, "box");
  const auto corners = BoxCorners(box);
  return {ContainsUnchecked(corners[0]), ContainsUnchecked(corners[1]),
          ContainsUnchecked(corners[2]), ContainsUnchecked(corners[3])};
}

bool DrivableArea::ContainsBox(const Box2& box) const {
  const auto inside = CornersInside(box);
  return inside[0] && inside[1] && inside[2] && inside[3];
}

}  // namespace sng::collision
