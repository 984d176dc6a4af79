#include "pdm/polyline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace sng::pdm {
namespace {

constexpr Eigen::Index kCoarseStride = 8;  // vertices per coarse vertex in the first pass
constexpr Eigen::Index kFineWindow = 24;   // segments each side of the coarse match

// numpy's argmin rule: the first minimum, or the first NaN if any.
struct ArgMin {
  Eigen::Index index = 0;
  double value = std::numeric_limits<double>::infinity();
  bool started = false;
  bool nan = false;
  // Returns false once a NaN was taken (nothing later can replace it).
  bool Offer(Eigen::Index i, double v) {
    if (nan) return false;
    if (std::isnan(v)) {
      index = i, value = v, nan = true;
      return false;
    }
    if (!started || v < value) index = i, value = v, started = true;
    return true;
  }
};

double Sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : (std::isnan(x) ? x : 0.0)); }

}  // namespace

Projection ProjectPoints(const Points2& points, const Points2& polyline) {
  const Eigen::Index m = polyline.rows();
  if (m < 2) {
    throw std::invalid_argument("polyline must have shape (M >= 2, 2), got (" + std::to_string(m) +
                                ", 2)");
  }
  const Eigen::Index num_seg = m - 1;
  std::vector<double> dx(num_seg), dy(num_seg), seg_len(num_seg), s0(num_seg), len2(num_seg);
  double cum = 0.0;
  for (Eigen::Index i = 0; i < num_seg; ++i) {
    dx[i] = polyline(i + 1, 0) - polyline(i, 0);
    dy[i] = polyline(i + 1, 1) - polyline(i, 1);
    seg_len[i] = std::sqrt(dx[i] * dx[i] + dy[i] * dy[i]);
    s0[i] = cum;
    cum += seg_len[i];
    len2[i] = std::max(seg_len[i] * seg_len[i], 1e-12);
  }
  const bool coarse_to_fine = num_seg > 64;
  const Eigen::Index window = coarse_to_fine ? 2 * kFineWindow : num_seg;
  Projection out{Eigen::VectorXd(points.rows()), Eigen::VectorXd(points.rows())};
  for (Eigen::Index p = 0; p < points.rows(); ++p) {
    const double px = points(p, 0), py = points(p, 1);
    Eigen::Index lo = 0;
    if (coarse_to_fine) {
      ArgMin nearest;
      for (Eigen::Index c = 0, v = 0; v < m; ++c, v += kCoarseStride) {
        const double ex = px - polyline(v, 0), ey = py - polyline(v, 1);
        if (!nearest.Offer(c, ex * ex + ey * ey)) break;
      }
      lo = std::clamp(nearest.index * kCoarseStride - kFineWindow, Eigen::Index{0},
                      std::max(num_seg - 2 * kFineWindow, Eigen::Index{0}));
    }
    ArgMin best;
    double best_u = 0.0;
    for (Eigen::Index w = 0; w < window; ++w) {
      const Eigen::Index k = std::min(lo + w, num_seg - 1);
      const double rx = px - polyline(k, 0), ry = py - polyline(k, 1);
      const double u = std::clamp((rx * dx[k] + ry * dy[k]) / len2[k], 0.0, 1.0);
      const double ex = rx - u * dx[k], ey = ry - u * dy[k];
      const bool go_on = best.Offer(w, ex * ex + ey * ey);
      if (best.index == w) best_u = u;
      if (!go_on) break;
    }
    const Eigen::Index k = std::min(lo + best.index, num_seg - 1);
    const double rx = px - polyline(k, 0), ry = py - polyline(k, 1);
    out.s(p) = s0[k] + best_u * seg_len[k];
    const double cross = dx[k] * ry - dy[k] * rx;
    out.lateral(p) = Sign(cross) * std::sqrt(best.value);
  }
  return out;
}

}  // namespace sng::pdm
