// The viewer's live feed, one core:
//  - LiveUpdateJson: one frame of the twin's size (27 markers, 6 cameras of 512 x 512 with
//    their blobs, the figure's 15 joint centres) as the message the page reads, with each marker
//    reprojected into every camera: what the feed's own thread does per update (60 a second);
//  - the same message through civetweb to one WebSocket client on loopback (civetweb's own
//    client): messages per second the server can push, far above the display's 60.
// Run: build/bin/view_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only

#include <benchmark/benchmark.h>
#include <civetweb.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "core/random_draws.h"
#include "sim/studio.h"
#include "view/live_feed.h"
#include "view/web_server.h"

namespace mocap::view {
namespace {

const recon::Rig& Rig() {
  static const recon::Rig rig = sim::MakeRingRig({});
  return rig;
}

LiveUpdate TwinSizedUpdate() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  LiveUpdate up;
  up.frame_id = 1234;
  up.timestamp_s = 1234 / 262.0;
  for (int k = 0; k < 27; ++k) {
    io::MarkerSample s;
    s.state = k % 9 == 0 ? io::MarkerSampleState::kFilled : io::MarkerSampleState::kMeasured;
    s.position_m = Draw3(u, rng).cwiseProduct(Eigen::Vector3d(1, 1, 2)) + Eigen::Vector3d(0, 0, 1);
    up.markers.markers.push_back(s);
  }
  for (int s = 0; s < 15; ++s) up.joint_centres.push_back(Draw3(u, rng) + Eigen::Vector3d(0, 0, 1));
  for (size_t c = 0; c < Rig().cameras.size(); ++c) {
    std::vector<Eigen::Vector2d>& blobs = up.blobs.emplace_back();
    for (int k = 0; k < 25; ++k) blobs.emplace_back(256 + 400 * u(rng), 256 + 400 * u(rng));
  }
  up.status = {{"frames", 1234},
               {"framesLost", 0},
               {"recording", false},
               {"stagesMs", {{"recon", 0.07}, {"ik", 0.02}}}};
  return up;
}

void BM_LiveUpdateJson(benchmark::State& state) {
  const LiveUpdate up = TwinSizedUpdate();
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = LiveUpdateJson(up, Rig());
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["message_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_LiveUpdateJson)->Unit(benchmark::kMicrosecond);

int CountMessage(mg_connection*, int flags, char*, size_t, void* count) {
  if ((flags & 0xf) == MG_WEBSOCKET_OPCODE_TEXT) ++*static_cast<std::atomic<int64_t>*>(count);
  return 1;
}

void BM_BroadcastToOneClient(benchmark::State& state) {
  const std::string dir = std::filesystem::temp_directory_path().string() + "/view_bench_page";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/index.html") << "<!doctype html>";
  WebServerOptions o;
  o.port = 0;
  o.page_dir = dir;
  WebServer server(o, [](const HttpRequest&) { return std::nullopt; });
  std::atomic<int64_t> received{0};
  char error[256] = {};
  mg_connection* client =
      mg_connect_websocket_client("127.0.0.1", server.port(), 0, error, sizeof error, "/ws",
                                  nullptr, CountMessage, nullptr, &received);
  if (!client) {
    state.SkipWithError(error);
    return;
  }
  while (server.clients() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const std::string text = LiveUpdateJson(TwinSizedUpdate(), Rig());
  int64_t sent = 0;
  for (auto _ : state) sent += server.Broadcast(text);
  while (received < sent)
    std::this_thread::sleep_for(std::chrono::microseconds(100));  // all delivered
  state.SetItemsProcessed(sent);
  state.SetBytesProcessed(sent * static_cast<int64_t>(text.size()));
  mg_close_connection(client);
}
BENCHMARK(BM_BroadcastToOneClient)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace mocap::view

BENCHMARK_MAIN();
