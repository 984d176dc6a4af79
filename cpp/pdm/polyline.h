// Projection of points onto a polyline, as the PDM score's metrics and the reference planner use
// it (the one implementation behind python/sng/geometry.py project_points).
#pragma once

#include <Eigen/Core>

namespace sng::pdm {

using Points2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

// Nearest projection of each point (N, 2) on polyline (M >= 2, 2): arc length from the polyline
// start (s) and signed lateral offset (left of the driving direction positive, 0 on the line).
// Polylines of more than 64 segments are searched coarse to fine: the nearest of every 8th
// vertex, then the 48 segments around it exactly (exact unless another part of the polyline
// comes within reach, loops). Ties go to the first segment; a NaN point gives NaN. Throws
// std::invalid_argument when the polyline has fewer than 2 points.
struct Projection {
  Eigen::VectorXd s;
  Eigen::VectorXd lateral;
};
Projection ProjectPoints(const Points2& points, const Points2& polyline);

}  // namespace sng::pdm
