#include "sng/segment_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace sng {

namespace {

// Clamps a cell coordinate computed in double into int range before the cast.
int ToCell(double v) {
  constexpr double kLimit = 1e9;
  return static_cast<int>(std::floor(std::clamp(v, -kLimit, kLimit)));
}

}  // namespace

int SegmentGrid::CellX(double x) const { return ToCell((x - origin_x_) / cell_size_); }
int SegmentGrid::CellY(double y) const { return ToCell((y - origin_y_) / cell_size_); }

SegmentGrid::SegmentGrid(const std::vector<Eigen::Vector2d>& points, double cell_size_m)
    : cell_size_(cell_size_m) {
  if (points.size() < 2) return;
  double max_x = points[0].x();
  double max_y = points[0].y();
  origin_x_ = points[0].x();
  origin_y_ = points[0].y();
  for (const Eigen::Vector2d& p : points) {
    origin_x_ = std::min(origin_x_, p.x());
    origin_y_ = std::min(origin_y_, p.y());
    max_x = std::max(max_x, p.x());
    max_y = std::max(max_y, p.y());
  }
  nx_ = CellX(max_x) + 1;
  ny_ = CellY(max_y) + 1;
  // (key, segment) for every cell each segment passes through (grid traversal after Amanatides
  // and Woo), then grouped by key.
  std::vector<std::pair<int64_t, int>> entries;
  const int n = static_cast<int>(points.size()) - 1;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d a = points[i];
    const Eigen::Vector2d b = points[i + 1];
    int ix = std::clamp(CellX(a.x()), 0, nx_ - 1);
    int iy = std::clamp(CellY(a.y()), 0, ny_ - 1);
    const int jx = std::clamp(CellX(b.x()), 0, nx_ - 1);
    const int jy = std::clamp(CellY(b.y()), 0, ny_ - 1);
    const double dx = b.x() - a.x();
    const double dy = b.y() - a.y();
    const int step_x = dx > 0 ? 1 : -1;
    const int step_y = dy > 0 ? 1 : -1;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double next_x = origin_x_ + (ix + (step_x > 0 ? 1 : 0)) * cell_size_;
    const double next_y = origin_y_ + (iy + (step_y > 0 ? 1 : 0)) * cell_size_;
    double t_max_x = dx != 0 ? (next_x - a.x()) / dx : kInf;
    double t_max_y = dy != 0 ? (next_y - a.y()) / dy : kInf;
    const double t_delta_x = dx != 0 ? cell_size_ / std::abs(dx) : kInf;
    const double t_delta_y = dy != 0 ? cell_size_ / std::abs(dy) : kInf;
    const int max_steps = std::abs(jx - ix) + std::abs(jy - iy);
    auto add = [&entries, i, this](int cell_x, int cell_y) {
      const std::pair<int64_t, int> entry(static_cast<int64_t>(cell_x) * ny_ + cell_y, i);
      if (entries.empty() || entries.back() != entry) entries.push_back(entry);
    };
    add(ix, iy);
    for (int k = 0; k < max_steps && (ix != jx || iy != jy); ++k) {
      if (t_max_x < t_max_y) {
        ix += step_x;
        t_max_x += t_delta_x;
      } else {
        iy += step_y;
        t_max_y += t_delta_y;
      }
      ix = std::clamp(ix, 0, nx_ - 1);
      iy = std::clamp(iy, 0, ny_ - 1);
      add(ix, iy);
    }
    // Rounding can end the walk one cell short: the end cell is always listed.
    add(jx, jy);
  }
  std::sort(entries.begin(), entries.end());
  entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
  segments_.reserve(entries.size());
  for (const auto& [key, segment] : entries) {
    if (keys_.empty() || keys_.back() != key) {
      keys_.push_back(key);
      offsets_.push_back(static_cast<int>(segments_.size()));
    }
    segments_.push_back(segment);
  }
  offsets_.push_back(static_cast<int>(segments_.size()));
}

const int* SegmentGrid::CellBegin(int ix, int iy, const int** end) const {
  const int64_t key = static_cast<int64_t>(ix) * ny_ + iy;
  const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
  if (it == keys_.end() || *it != key) {
    *end = nullptr;
    return nullptr;
  }
  const std::size_t k = static_cast<std::size_t>(it - keys_.begin());
  *end = segments_.data() + offsets_[k + 1];
  return segments_.data() + offsets_[k];
}

}  // namespace sng
