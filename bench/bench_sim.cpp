// Cost of the simulator (relalt::sim): one rendered frame of the paper's 640×480 scene and of the
// 1080p uav flight, with the image buffer reused (what `relalt demo` and the tests pay per frame).
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "relalt/sim.hpp"

namespace {

void BM_sim_render(benchmark::State& state, const char* scenario) {
  const relalt::sim::Simulator s(relalt::sim::scenario(scenario, 40));
  cv::Mat img;
  int k = 0;
  for (auto _ : state) {
    s.render_image(k, img);
    benchmark::DoNotOptimize(img.data);
    k = (k + 1) % s.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetLabel(std::to_string(img.cols) + "x" + std::to_string(img.rows));
}

}  // namespace

BENCHMARK_CAPTURE(BM_sim_render, paper_stationary, "paper-stationary")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_sim_render, uav, "uav")->Unit(benchmark::kMillisecond);
