// Speed of the SNG core (issue 3 targets): one ComputeSng on a 5 km, 5,000-point route with a
// progress hint (<= 5 us) and without one (<= 100 us), and the parts, in the same run.
//   build/bin/sng_core_benchmark

#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "sng/sng.h"

namespace sng {
namespace {

// A 5 km winding route with 5,000 points (1 m apart) and a maneuver every 250 m.
Route MakeRoute() {
  std::vector<Eigen::Vector2d> pts;
  Eigen::Vector2d p(0, 0);
  double yaw = 0;
  for (int i = 0; i < 5000; ++i) {
    pts.push_back(p);
    yaw += 0.02 * std::sin(i / 150.0);
    p += Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  }
  std::vector<Maneuver> maneuvers;
  for (double s = 250; s < 4990; s += 250) {
    maneuvers.push_back({s, static_cast<int>(s) % 500 ? Action::kTurnLeft : Action::kEnterRoundabout,
                         static_cast<int>(s) % 500 ? Hint::kNone : Hint::kTakeRoundaboutExit,
                         static_cast<int>(s) % 500 ? 0 : 2});
  }
  return Route(pts, maneuvers);
}

std::vector<Pose2> MakePoses(const Route& route, int n) {
  std::vector<Pose2> poses;
  for (int i = 0; i < n; ++i) {
    const double s = route.length() * (i + 0.5) / n;
    const Eigen::Vector2d q = route.PointAt(s);
    poses.push_back({q.x() + 0.3, q.y() - 0.2, route.YawAt(s) + 0.05});
  }
  return poses;
}

void BM_ComputeSngHinted(benchmark::State& state) {
  const Route route = MakeRoute();
  const auto poses = MakePoses(route, 997);
  const SngParams params;
  std::size_t i = 0;
  for (auto _ : state) {
    const Pose2& ego = poses[i++ % poses.size()];
    const double hint = route.length() * ((i - 1) % poses.size() + 0.5) / poses.size() - 0.5;
    benchmark::DoNotOptimize(ComputeSng(route, ego, 10.0, hint, params));
  }
}
BENCHMARK(BM_ComputeSngHinted);

void BM_ComputeSngGlobal(benchmark::State& state) {
  const Route route = MakeRoute();
  const auto poses = MakePoses(route, 997);
  const SngParams params;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ComputeSng(route, poses[i++ % poses.size()], 10.0, {}, params));
  }
}
BENCHMARK(BM_ComputeSngGlobal);

void BM_ComputeSngHintedNoisy(benchmark::State& state) {
  const Route route = MakeRoute();
  const auto poses = MakePoses(route, 997);
  SngParams params;
  params.noise.enabled = true;
  std::size_t i = 0;
  for (auto _ : state) {
    const Pose2& ego = poses[i % poses.size()];
    const double hint = route.length() * (i % poses.size() + 0.5) / poses.size() - 0.5;
    benchmark::DoNotOptimize(ComputeSng(route, ego, 10.0, hint, params, i));
    ++i;
  }
}
BENCHMARK(BM_ComputeSngHintedNoisy);

void BM_LocalizeHinted(benchmark::State& state) {
  const Route route = MakeRoute();
  const auto poses = MakePoses(route, 997);
  const SngParams params;
  std::size_t i = 0;
  for (auto _ : state) {
    const double hint = route.length() * (i % poses.size() + 0.5) / poses.size() - 0.5;
    benchmark::DoNotOptimize(Localize(route, poses[i % poses.size()], hint, params));
    ++i;
  }
}
BENCHMARK(BM_LocalizeHinted);

void BM_LocalizeGlobal(benchmark::State& state) {
  const Route route = MakeRoute();
  const auto poses = MakePoses(route, 997);
  const SngParams params;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(Localize(route, poses[i++ % poses.size()], {}, params));
  }
}
BENCHMARK(BM_LocalizeGlobal);

void BM_TbtText(benchmark::State& state) {
  const Tbt tbt{Action::kEnterRoundabout, 35, 4, Action::kTurnLeft, Hint::kTakeRoundaboutExit, 3};
  for (auto _ : state) benchmark::DoNotOptimize(TbtText(tbt));
}
BENCHMARK(BM_TbtText);

void BM_RouteConstruction(benchmark::State& state) {
  const Route route = MakeRoute();
  for (auto _ : state) benchmark::DoNotOptimize(Route(route.points(), route.maneuvers()));
}
BENCHMARK(BM_RouteConstruction);

}  // namespace
}  // namespace sng

BENCHMARK_MAIN();
