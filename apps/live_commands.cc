#include "apps/live_commands.h"

#include <arpa/inet.h>

#include <cstdio>
#include <filesystem>
#include <optional>

#include "capture/fake_gv_cameras.h"
#include "capture/frame_file.h"
#include "capture/live_rig.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "scenarios/scenario.h"

namespace mocap::apps {
namespace {

// "a.b.c.d" + k, as text; InputError naming the option on a bad address.
std::string AddressPlus(const std::string& first, int k) {
  in_addr a{};
  if (inet_pton(AF_INET, first.c_str(), &a) != 1)
    throw InputError("--first-address: '" + first + "' is not an IPv4 address");
  a.s_addr = htonl(ntohl(a.s_addr) + static_cast<uint32_t>(k));
  char text[INET_ADDRSTRLEN];
  inet_ntop(AF_INET, &a, text, sizeof text);
  return text;
}

capture::FakeCameraOutage ParseOutage(const std::string& text, int cameras) {
  capture::FakeCameraOutage o;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d:%lf:%lf%c", &o.camera, &o.start_s, &o.duration_s, &tail) != 3) {
    throw InputError("--outage: '" + text + "' is not CAMERA:START_S:DURATION_S");
  }
  if (o.camera < 0 || o.camera >= cameras) {
    throw InputError("--outage: camera " + std::to_string(o.camera) +
                     " is not one of the rig's 0.." + std::to_string(cameras - 1));
  }
  if (o.start_s < 0 || o.duration_s <= 0)
    throw InputError("--outage: '" + text + "': start must be >= 0 and duration > 0");
  return o;
}

// A frame recording played again and again, each pass's frame ids and times following the
// last's: long sessions (the live latency benchmark) from a short recording.
class LoopingFileSource : public capture::FrameSource {
 public:
  LoopingFileSource(const std::string& path, double fps)
      : path_(path), fps_(fps), file_(std::make_unique<capture::FileSource>(path)) {}
  std::optional<capture::FrameSet> Next() override {
    std::optional<capture::FrameSet> set = file_->Next();
    if (!set) {
      if (pass_frames_ == 0) return std::nullopt;
      offset_ += pass_frames_;
      file_ = std::make_unique<capture::FileSource>(path_);
      set = file_->Next();
      if (!set) return std::nullopt;
    }
    if (offset_ == 0) {
      if (first_ < 0) first_ = set->frame_id;
      pass_frames_ = set->frame_id - first_ + 1;
    }
    set->frame_id += offset_;
    set->timestamp_s += offset_ / fps_;
    for (capture::Frame& f : set->frames) {
      f.frame_id += offset_;
      f.timestamp_s += offset_ / fps_;
    }
    return set;
  }
  int num_cameras() const override { return file_->num_cameras(); }

 private:
  std::string path_;
  double fps_;
  std::unique_ptr<capture::FileSource> file_;
  int64_t first_ = -1, pass_frames_ = 0, offset_ = 0;
};

}  // namespace

int FakeCameras(const FakeCamerasArgs& a, const std::atomic<bool>* stop) {
  scenarios::Scenario s = scenarios::LoadScenario(a.scenario);
  scenarios::OverrideGlBackend(a.gl, &s);
  if (!(a.serve_fps > 0 && a.serve_fps <= 10000))
    throw InputError("--serve-fps: must be in (0, 10000]");
  const auto model = scenarios::BuildModel(s);
  const recon::Rig rig = scenarios::MakeTrueRig(s);
  const int n = static_cast<int>(rig.cameras.size());

  capture::FakeGvCamerasOptions options;
  options.fps = rig.fps;
  options.max_sets = a.max_frames;
  if (a.queue_frames < 1) throw InputError("--queue-frames: at least 1");
  options.queue_frames = a.queue_frames;
  for (int k = 0; k < n; ++k) {
    options.addresses.push_back(AddressPlus(a.first_address, k));
    options.serials.push_back(rig.cameras[k].name);
  }
  for (const std::string& o : a.outages) options.outages.push_back(ParseOutage(o, n));

  std::optional<capture::SimSource> sim;
  std::unique_ptr<capture::FrameSource> file;
  capture::FrameSource* source;
  if (a.recording.empty()) {
    if (a.loop) throw InputError("--loop: plays a --recording again and again");
    sim.emplace(*model, scenarios::MakeMotion(s, *model), rig, s.source);
    source = &*sim;
  } else {
    if (a.loop) {
      file = std::make_unique<LoopingFileSource>(a.recording, rig.fps);
    } else {
      file = std::make_unique<capture::FileSource>(a.recording);
    }
    if (file->num_cameras() != n) {
      throw InputError(a.recording + ": " + std::to_string(file->num_cameras()) +
                       " cameras, the scenario's rig has " + std::to_string(n));
    }
    source = file.get();
  }
  capture::FakeGvCameras server(source, options);

  capture::LiveRig live;
  live.fps = rig.fps;
  live.acquisition_fps = a.serve_fps;
  live.lost_after_s = 1.0;
  live.end_after_s = 3.0;  // the fake cameras vanish when they are done: that ends the session
  for (int k = 0; k < n; ++k) {
    live.cameras.push_back({rig.cameras[k].name, options.addresses[k], "",
                            rig.cameras[k].intrinsics.width, rig.cameras[k].intrinsics.height});
  }
  // Written once every camera listens, so a client that waits for the file finds them.
  const std::string tmp = a.rig_out + ".tmp";
  capture::SaveLiveRig(live, tmp);
  std::filesystem::rename(tmp, a.rig_out);
  std::fprintf(stderr, "mocap fake-cameras: %d cameras at %s..%s, %.0f fps each (rig file %s)\n", n,
               options.addresses.front().c_str(), options.addresses.back().c_str(), a.serve_fps,
               a.rig_out.c_str());
  server.Serve(stop);
  const capture::FakeGvCamerasStats st = server.stats();
  std::fprintf(stderr, "mocap fake-cameras: served %lld frame sets\n",
               static_cast<long long>(st.sets));
  for (int k = 0; k < n; ++k) {
    std::fprintf(stderr, "  %-8s %lld frames, %lld repeated, %lld dropped in outages\n",
                 rig.cameras[k].name.c_str(), static_cast<long long>(st.served[k]),
                 static_cast<long long>(st.repeats[k]), static_cast<long long>(st.skipped[k]));
  }
  return 0;
}

std::unique_ptr<capture::AravisSource> OpenCameras(const std::string& rig_file,
                                                   const recon::Rig& rig, int64_t max_sets,
                                                   const std::atomic<bool>* stop) {
  capture::LiveRig live = capture::LoadLiveRig(rig_file);
  if (live.cameras.size() != rig.cameras.size()) {
    throw InputError(rig_file + ": " + std::to_string(live.cameras.size()) +
                     " cameras, the scenario's rig has " + std::to_string(rig.cameras.size()));
  }
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    if (live.cameras[k].name != rig.cameras[k].name) {
      throw InputError(rig_file + ": camera " + std::to_string(k) + " is '" + live.cameras[k].name +
                       "', the rig's is '" + rig.cameras[k].name + "'");
    }
  }
  if (live.end_after_s <= 0) live.end_after_s = 5.0;  // a run ends when every camera has gone
  auto source = std::make_unique<capture::AravisSource>(live, max_sets, stop);
  std::string missing;
  if (!source->WaitForCameras(10.0, &missing)) {
    throw InputError(rig_file + ": no answer from " + missing);
  }
  return source;
}

}  // namespace mocap::apps
