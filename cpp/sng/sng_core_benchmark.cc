// Speed of the SNG core (issue 3 targets): one ComputeSng on a 5 km, 5,000-point route with a
// progress hint (<= 5 us) and without one (<= 100 us), the parts, and the exhaustive global
// localisation as the baseline of the grid search, all in the same run.
//   build/bin/sng_core_benchmark

#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "sng/sng.h"

namespace sng {
namespace {

// A 5 km winding route with 5,000 points (1 m apart), a maneuver every 250 m, and 997 poses
// spread along it (0.3 m / -0.2 m off, yawed 0.05 rad), each with the progress hint of a
// previous cycle 0.5 m behind.
struct Scene {
  Route route;
  std::vector<Pose2> poses;
  std::vector<double> hints;

  static Scene Make() {
    std::vector<Eigen::Vector2d> pts;
    Eigen::Vector2d p(0, 0);
    double yaw = 0;
    for (int i = 0; i < 5000; ++i) {
      pts.push_back(p);
      yaw += 0.02 * std::sin(i / 150.0);
      p += Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    }
    std::vector<Maneuver> maneuvers;
    for (int s = 250; s < 4990; s += 250) {
      const bool roundabout = s % 500 == 0;
      maneuvers.push_back(
          {static_cast<double>(s), roundabout ? Action::kEnterRoundabout : Action::kTurnLeft,
           roundabout ? Hint::kTakeRoundaboutExit : Hint::kNone, roundabout ? 2 : 0});
    }
    Scene scene{Route(pts, maneuvers), {}, {}};
    const int n = 997;
    for (int i = 0; i < n; ++i) {
      const double s = scene.route.length() * (i + 0.5) / n;
      const Eigen::Vector2d q = scene.route.PointAt(s);
      scene.poses.push_back({q.x() + 0.3, q.y() - 0.2, scene.route.YawAt(s) + 0.05});
      scene.hints.push_back(s - 0.5);
    }
    return scene;
  }
};

const Scene& GetScene() {
  static const Scene scene = Scene::Make();
  return scene;
}

// Runs `fn(pose, hint, iteration)` over the scene's poses in turn.
template <typename Fn>
void RunOverPoses(benchmark::State& state, Fn fn) {
  const Scene& scene = GetScene();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i % scene.poses.size();
    benchmark::DoNotOptimize(fn(scene.route, scene.poses[k], scene.hints[k], i));
    ++i;
  }
}

void BM_ComputeSngHinted(benchmark::State& state) {
  const SngParams params;
  RunOverPoses(state, [&](const Route& r, const Pose2& ego, double hint, std::size_t) {
    return ComputeSng(r, ego, 10.0, hint, params);
  });
}
BENCHMARK(BM_ComputeSngHinted);

void BM_ComputeSngGlobal(benchmark::State& state) {
  const SngParams params;
  RunOverPoses(state, [&](const Route& r, const Pose2& ego, double, std::size_t) {
    return ComputeSng(r, ego, 10.0, std::nullopt, params);
  });
}
BENCHMARK(BM_ComputeSngGlobal);

void BM_ComputeSngHintedNoisy(benchmark::State& state) {
  SngParams params;
  params.noise.enabled = true;
  RunOverPoses(state, [&](const Route& r, const Pose2& ego, double hint, std::size_t i) {
    return ComputeSng(r, ego, 10.0, hint, params, i);
  });
}
BENCHMARK(BM_ComputeSngHintedNoisy);

void BM_LocalizeHinted(benchmark::State& state) {
  const SngParams params;
  RunOverPoses(state, [&](const Route& r, const Pose2& ego, double hint, std::size_t) {
    return Localize(r, ego, hint, params);
  });
}
BENCHMARK(BM_LocalizeHinted);

void BM_LocalizeGlobalGrid(benchmark::State& state) {
  const SngParams params;
  RunOverPoses(state, [&](const Route& r, const Pose2& ego, double, std::size_t) {
    return Localize(r, ego, std::nullopt, params);
  });
}
BENCHMARK(BM_LocalizeGlobalGrid);

void BM_LocalizeGlobalExhaustive(benchmark::State& state) {
  const SngParams params;
  RunOverPoses(state, [&](const Route& r, const Pose2& ego, double, std::size_t) {
    return LocalizeExhaustive(r, ego, params);
  });
}
BENCHMARK(BM_LocalizeGlobalExhaustive);

void BM_TbtText(benchmark::State& state) {
  const Tbt tbt{Action::kEnterRoundabout, 35, 4, Action::kTurnLeft, Hint::kTakeRoundaboutExit, 3};
  for (auto _ : state) benchmark::DoNotOptimize(TbtText(tbt));
}
BENCHMARK(BM_TbtText);

void BM_RouteConstruction(benchmark::State& state) {
  const Route& route = GetScene().route;
  for (auto _ : state) benchmark::DoNotOptimize(Route(route.points(), route.maneuvers()));
}
BENCHMARK(BM_RouteConstruction);

void BM_RouteConstructionAndGrid(benchmark::State& state) {
  const Route& route = GetScene().route;
  for (auto _ : state) {
    const Route copy(route.points(), route.maneuvers());
    benchmark::DoNotOptimize(copy.grid().nx());
  }
}
BENCHMARK(BM_RouteConstructionAndGrid);

}  // namespace
}  // namespace sng

BENCHMARK_MAIN();
