#pragma once

// A uniform grid over a polyline's segments, for the global (unhinted) localisation: each cell
// lists every segment that passes through it, so a ring search around the ego visits only the
// segments near it.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace sng {

class SegmentGrid {
 public:
  SegmentGrid() = default;
  // Cells of `cell_size_m` over the bounding box of `points`; segment i is points[i]..points[i+1].
  SegmentGrid(const std::vector<Eigen::Vector2d>& points, double cell_size_m);

  double cell_size() const { return cell_size_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  // Cell column / row of a point; may lie outside [0, nx) x [0, ny) for points off the box.
  int CellX(double x) const;
  int CellY(double y) const;
  // Segments listed in cell (ix, iy) (inside the box), as [begin, end) of int indices.
  const int* CellBegin(int ix, int iy, const int** end) const;

 private:
  double cell_size_ = 1.0;
  double origin_x_ = 0.0;
  double origin_y_ = 0.0;
  int nx_ = 0;
  int ny_ = 0;
  std::vector<int64_t> keys_;  // sorted occupied cells, key = ix * ny + iy
  std::vector<int> offsets_;   // keys_.size() + 1 offsets into segments_
  std::vector<int> segments_;  // segment indices, grouped by cell
};

}  // namespace sng
