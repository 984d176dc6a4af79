// Drivable area as a union of simple polygons, and box-in-area tests (NAVSIM's DAC rule: a box
// is inside when each of its four corners lies in some polygon of the union).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "collision/collision.h"

namespace sng::collision {

class DrivableArea {
 public:
  // polygons: simple polygons (at least 3 finite vertices each, either orientation, closing
  // vertex optional), world frame. An empty list is an area that contains nothing.
  // Throws std::invalid_argument naming polygons[i] (and the vertex) on bad input.
  explicit DrivableArea(std::vector<std::vector<Eigen::Vector2d>> polygons);

  // True when the point lies inside (or on the boundary of) at least one polygon.
  // Throws std::invalid_argument on a non-finite point.
  bool Contains(const Eigen::Vector2d& point) const;

  // Contains() for each corner of the box, in BoxCorners() order (FL, RL, RR, FR).
  std::array<bool, 4> CornersInside(const Box2& box) const;

  // True when all four corners of the box are inside.
  bool ContainsBox(const Box2& box) const;

  size_t num_polygons() const { return polygons_.size(); }

 private:
  bool ContainsUnchecked(const Eigen::Vector2d& point) const;

  std::vector<std::vector<Eigen::Vector2d>> polygons_;
  std::vector<Eigen::Vector4d> bounds_;  // min x, min y, max x, max y of each polygon
};

}  // namespace sng::collision
