// Cost of the PDM score's plan-tracking simulation: B references of 41 steps (4 s at 10 Hz), the
// batch one scene's reference planner (15 proposals) or a whole evaluation (B = 1000) needs.
// For scale in the same run: BM_LqrGainTable, the gain table a Tracker computes once.
#include <cmath>

#include <benchmark/benchmark.h>

#include "pdm/tracker.h"

namespace sng::pdm {
namespace {

constexpr int kSteps = 41;

// Gently curving references at 3..15 m/s.
Reference Curves(int b) {
  Reference r;
  for (RowMatrix* m : {&r.x, &r.y, &r.yaw, &r.speed, &r.accel, &r.curvature}) {
    m->setZero(b, kSteps);
  }
  for (int i = 0; i < b; ++i) {
    const double v = 3.0 + 12.0 * (i % 7) / 6.0;
    const double kappa = 0.002 * ((i % 5) - 2);
    for (int k = 0; k < kSteps; ++k) {
      const double s = v * 0.1 * k;
      r.x(i, k) = s;
      r.y(i, k) = 0.5 * kappa * s * s;
      r.yaw(i, k) = kappa * s;
      r.speed(i, k) = v;
      r.curvature(i, k) = kappa;
    }
  }
  return r;
}

void BM_LqrGainTable(benchmark::State& state) {
  const TrackerParams p;
  for (auto _ : state) benchmark::DoNotOptimize(LqrGainTable(p));
}
BENCHMARK(BM_LqrGainTable);

void BM_Simulate(benchmark::State& state) {
  const int b = static_cast<int>(state.range(0));
  const Reference r = Curves(b);
  const Eigen::VectorXd v = r.speed.col(0);
  const Tracker tracker{TrackerParams{}};
  for (auto _ : state) benchmark::DoNotOptimize(tracker.Simulate(r, v));
  state.SetItemsProcessed(state.iterations() * b);  // plans simulated
}
BENCHMARK(BM_Simulate)->Arg(1)->Arg(16)->Arg(1000);

}  // namespace
}  // namespace sng::pdm

BENCHMARK_MAIN();
