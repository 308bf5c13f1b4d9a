// Instruction count of Tracker::update, for comparisons that machine load does not disturb:
//   valgrind --tool=callgrind --toggle-collect='*run_updates*' build/bench/bench/relalt_tracker_instructions [W H]
// runs the benchmark's sequence (tracker_sequence.hpp) through 200 updates of both points (grey)
// and prints how many were lost (0 for the count to mean anything). See bench/README.md.
#include <cstdio>
#include <cstdlib>

#include "relalt/tracker.hpp"
#include "tracker_sequence.hpp"

namespace {

__attribute__((noinline)) int run_updates(relalt::Tracker& t, const std::vector<cv::Mat>& frames, int n) {
  int lost = 0;
  for (int i = 1; i <= n; ++i) {
    const relalt::TrackResult r = t.update(frames[static_cast<size_t>(relalt::bench::frame_index(i))]);
    for (const auto& p : r.points) lost += p.state != relalt::PointState::tracking;
  }
  return lost;
}

}  // namespace

int main(int argc, char** argv) {
  const int w = argc > 2 ? std::atoi(argv[1]) : 640, h = argc > 2 ? std::atoi(argv[2]) : 480;
  const relalt::bench::Sequence& s = relalt::bench::sequence(w, h);
  relalt::Tracker t;
  if (t.init(s.grey[0], s.p1, s.p2).status != relalt::TrackStatus::ok) return 1;
  std::printf("%dx%d: 200 updates, %d point-updates lost\n", w, h, run_updates(t, s.grey, 200));
  return 0;
}
