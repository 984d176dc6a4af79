// Cost of the PDM-score collision workload: 40 ego steps against O objects over time.
// Baseline in the same run: BM_BoxesOverlapFcl, one FCL test per pair with no circle test.
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "collision/collision.h"
#include "collision/drivable_area.h"

namespace sng::collision {
namespace {

constexpr int kSteps = 40;

std::vector<Box2> Ego() {
  std::vector<Box2> ego;
  for (int t = 0; t < kSteps; ++t) ego.push_back(Box2{0.5 * t, 0.01 * t, 0.0, 4.9, 2.0});
  return ego;
}

// Objects spread around the ego path, some crossing it late.
std::vector<std::vector<Box2>> Objects(int n) {
  std::vector<std::vector<Box2>> objects(static_cast<size_t>(n));
  for (int o = 0; o < n; ++o) {
    for (int t = 0; t < kSteps; ++t) {
      objects[static_cast<size_t>(o)].push_back(
          Box2{5.0 * o - 20.0 + 0.3 * t, 3.5 * ((o % 5) - 2) + 0.02 * t, 0.1 * o, 4.5, 1.9});
    }
  }
  return objects;
}

void BM_CollisionMatrix(benchmark::State& state) {
  const auto ego = Ego();
  const auto objects = Objects(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(CollisionMatrix(ego, objects));
  state.SetItemsProcessed(state.iterations() * kSteps * state.range(0));
}
BENCHMARK(BM_CollisionMatrix)->Arg(1)->Arg(10)->Arg(50);

void BM_BoxesOverlapFcl(benchmark::State& state) {
  // Two boxes inside each other's bounding circle: every call reaches FCL.
  const Box2 a{0, 0, 0.0, 4.9, 2.0};
  const Box2 b{3.0, 2.5, 0.3, 4.5, 1.9};
  for (auto _ : state) benchmark::DoNotOptimize(BoxesOverlap(a, b));
}
BENCHMARK(BM_BoxesOverlapFcl);

void BM_ContainsBox(benchmark::State& state) {
  std::vector<Eigen::Vector2d> ring;
  const int n = static_cast<int>(state.range(0));
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * 3.14159265358979 * k / n;
    ring.emplace_back(50.0 * std::cos(a), 50.0 * std::sin(a));
  }
  const DrivableArea area({ring});
  const Box2 box{10, 5, 0.4, 4.9, 2.0};
  for (auto _ : state) benchmark::DoNotOptimize(area.ContainsBox(box));
}
BENCHMARK(BM_ContainsBox)->Arg(16)->Arg(256);

}  // namespace
}  // namespace sng::collision

BENCHMARK_MAIN();
