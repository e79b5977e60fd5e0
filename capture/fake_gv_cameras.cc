#include "capture/fake_gv_cameras.h"

#include <arv.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include "core/error.h"

namespace mocap::capture {
namespace {
using Clock = std::chrono::steady_clock;
constexpr double kTriggerPollHz = 2000;
constexpr int kWarmupCopies = 8;
}  // namespace

// One fake camera: its queue of frames to serve, filled by Serve() and emptied by Aravis's
// camera thread through the fill callback.
struct FakeSlot {
  int index = 0;
  std::string address, serial;
  double fps = 262;
  ArvGvFakeCamera* camera = nullptr;  // nullptr during an outage
  ArvFakeCamera* fake = nullptr;      // its registers
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Frame> queue;
  Frame last;  // served again when the next one is late
  bool has_last = false;
  int64_t served = 0, repeats = 0, skipped = 0;
  Clock::time_point last_fill{};  // the camera thread's last fill: a long gap, a new stream
  int warmup_left = 0;
};

namespace {

// Runs on the fake camera's own thread once per frame period. It waits briefly for the next
// frame: the same thread answers control packets (heartbeats), so it must not block for long.
void Fill(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* slot = static_cast<FakeSlot*>(data);
  std::unique_lock lock(slot->mutex);
  // A stream (re)starts: Aravis receivers give back their first few buffers unfilled, so the
  // first frame is served several times before it counts as served (a receiver keeps the
  // first good copy).
  const auto now = Clock::now();
  if (now - slot->last_fill > std::chrono::milliseconds(300)) slot->warmup_left = kWarmupCopies;
  slot->last_fill = now;
  const auto wait = std::chrono::duration<double>(std::min(0.05, 2.0 / slot->fps));
  if (slot->queue.empty())
    slot->changed.wait_for(lock, wait, [slot] { return !slot->queue.empty(); });
  if (slot->warmup_left > 0 && !slot->queue.empty()) {
    --slot->warmup_left;
    slot->last = slot->queue.front();
    slot->has_last = true;
  } else if (!slot->queue.empty()) {
    slot->last = std::move(slot->queue.front());
    slot->queue.pop_front();
    slot->has_last = true;
    ++slot->served;
    slot->changed.notify_all();
  } else if (slot->has_last) {
    ++slot->repeats;
  }
  // The buffer's own memory, of the region the receiver asked (width x height Mono8); its
  // received size is not set yet while the fake camera fills it.
  auto* pixels = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
  guint32 width = 0, height = 0;
  arv_fake_camera_read_register(slot->fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, &width);
  arv_fake_camera_read_register(slot->fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, &height);
  if (pixels == nullptr || width == 0 || height == 0) return;
  const size_t size = static_cast<size_t>(width) * height;
  if (!slot->has_last) {
    // Nothing to serve yet: a black frame stamped 0, older than any set a receiver waits for.
    std::memset(pixels, 0, size);
    arv_buffer_set_timestamp(buffer, 0);
    return;
  }
  const Image& image = slot->last.image;
  // The receiver asks the region; a different one is served black rather than misread.
  if (static_cast<int>(width) == image.width && static_cast<int>(height) == image.height) {
    std::memcpy(pixels, image.pixels.data(), size);
  } else {
    std::memset(pixels, 0, size);
  }
  // The frame's identity travels in its timestamp. The GVSP block id stays the fake camera's
  // own counter: it is 16 bits, 0 is invalid, and a frame served again needs a new one.
  const int64_t ns = std::llround(static_cast<double>(slot->last.frame_id) * 1e9 / slot->fps);
  arv_buffer_set_timestamp(buffer, static_cast<guint64>(ns));
  arv_buffer_set_system_timestamp(buffer, static_cast<guint64>(ns));
}

}  // namespace

class FakeGvCameras::Impl {
 public:
  Impl(FrameSource* source, const FakeGvCamerasOptions& options)
      : source_(source), options_(options) {
    if (static_cast<int>(options.addresses.size()) != source->num_cameras()) {
      throw InputError("fake cameras: " + std::to_string(options.addresses.size()) +
                       " addresses for " + std::to_string(source->num_cameras()) + " cameras");
    }
    // Aravis opens a second fake camera at an address without complaint; two would answer
    // every discovery and command alike.
    for (size_t k = 0; k < options.addresses.size(); ++k) {
      for (size_t j = 0; j < k; ++j) {
        if (options.addresses[j] == options.addresses[k]) {
          throw InputError("fake cameras: cameras " + std::to_string(j) + " and " +
                           std::to_string(k) + " both at " + options.addresses[k]);
        }
      }
    }
    for (int k = 0; k < source->num_cameras(); ++k) {
      auto slot = std::make_unique<FakeSlot>();
      slot->index = k;
      slot->address = options.addresses[k];
      slot->serial = k < static_cast<int>(options.serials.size()) ? options.serials[k]
                                                                  : "MOCAP" + std::to_string(k);
      slot->fps = options.fps;
      slots_.push_back(std::move(slot));
    }
    // The first frame set is taken before any camera listens: a camera never streams without
    // a frame of the source to serve (its own timestamps would not be on the rig's clock).
    // Opening first also checks every address before the source is run.
    first_ = source_->Next();
    if (first_) {
      for (Frame& f : first_->frames) {
        if (f.camera < 0 || f.camera >= static_cast<int>(slots_.size()) ||
            InOutage(f.camera, f.timestamp_s))
          continue;
        slots_[f.camera]->queue.push_back(std::move(f));
      }
      sets_ = 1;
    }
    try {
      for (auto& slot : slots_) Open(slot.get());
    } catch (...) {
      // The destructor does not run for a constructor that throws: the cameras already
      // listening (their threads and sockets) are closed here.
      for (auto& slot : slots_) Close(slot.get());
      throw;
    }
  }

  ~Impl() {
    for (auto& slot : slots_) Close(slot.get());
  }

  void Serve(const std::atomic<bool>* stop) {
    auto stopping = [stop] { return stop != nullptr && stop->load(); };
    while (first_ && !stopping() && (options_.max_sets <= 0 || sets_ < options_.max_sets)) {
      std::optional<FrameSet> set = source_->Next();
      if (!set) break;
      ++sets_;
      for (Frame& frame : set->frames) {
        if (frame.camera < 0 || frame.camera >= static_cast<int>(slots_.size())) continue;
        FakeSlot* slot = slots_[frame.camera].get();
        if (InOutage(frame.camera, frame.timestamp_s)) {
          if (slot->camera != nullptr) Drain(slot, stopping);  // what it was given before, it sends
          Close(slot);
          ++slot->skipped;
          continue;
        }
        const bool reopen = slot->camera == nullptr;
        std::unique_lock lock(slot->mutex);
        // Bounded: the source runs at most queue_frames ahead of what the cameras serve.
        while (static_cast<int>(slot->queue.size()) >= options_.queue_frames && !stopping()) {
          slot->changed.wait_for(lock, std::chrono::milliseconds(20));
        }
        slot->queue.push_back(std::move(frame));
        slot->changed.notify_all();
        lock.unlock();
        if (reopen) Open(slot);  // back after an outage, with its first frame queued
      }
    }
    // Let every camera serve what it holds, then keep answering for a while.
    for (auto& slot : slots_) Drain(slot.get(), stopping);
    const auto t0 = Clock::now();
    while (!stopping() &&
           std::chrono::duration<double>(Clock::now() - t0).count() < options_.linger_s) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  FakeGvCamerasStats stats() {
    FakeGvCamerasStats s;
    s.sets = sets_;
    for (auto& slot : slots_) {
      std::lock_guard lock(slot->mutex);
      s.served.push_back(slot->served);
      s.repeats.push_back(slot->repeats);
      s.skipped.push_back(slot->skipped);
    }
    return s;
  }

 private:
  // Waits until the camera has served its queue (a receiver must be taking its frames).
  template <typename Stopping>
  void Drain(FakeSlot* slot, Stopping stopping) {
    std::unique_lock lock(slot->mutex);
    while (slot->camera != nullptr && !slot->queue.empty() && !stopping()) {
      slot->changed.wait_for(lock, std::chrono::milliseconds(20));
    }
  }

  bool InOutage(int camera, double t) const {
    for (const FakeCameraOutage& o : options_.outages) {
      if (o.camera == camera && t >= o.start_s && t < o.start_s + o.duration_s) return true;
    }
    return false;
  }

  void Open(FakeSlot* slot) {
    ArvGvFakeCamera* camera =
        arv_gv_fake_camera_new_full(slot->address.c_str(), slot->serial.c_str(), nullptr);
    if (camera == nullptr || !arv_gv_fake_camera_is_running(camera)) {
      if (camera) g_object_unref(camera);
      throw RuntimeFailure("fake camera " + std::to_string(slot->index) + ": cannot listen at " +
                           slot->address +
                           " (not an address of this machine, or another camera is there)");
    }
    {
      std::lock_guard lock(slot->mutex);
      slot->camera = camera;
      slot->fake = arv_gv_fake_camera_get_fake_camera(camera);
    }
    arv_fake_camera_set_fill_pattern(slot->fake, Fill, slot);
    // In trigger mode the fake camera looks for a trigger this often (25 Hz by default): as
    // often as a receiver could ask, so that software triggers are served at once.
    arv_fake_camera_set_trigger_frequency(slot->fake, kTriggerPollHz);
  }

  // Closes the camera's sockets (it vanishes from the network); frames it held are dropped.
  void Close(FakeSlot* slot) {
    ArvGvFakeCamera* camera;
    {
      std::lock_guard lock(slot->mutex);
      camera = slot->camera;
      slot->camera = nullptr;
      slot->skipped += static_cast<int64_t>(slot->queue.size());
      slot->queue.clear();
      slot->changed.notify_all();
    }
    // Outside the lock: this joins the camera's thread, which may be waiting in Fill.
    if (camera) g_object_unref(camera);
  }

  FrameSource* source_;
  FakeGvCamerasOptions options_;
  std::vector<std::unique_ptr<FakeSlot>> slots_;
  int64_t sets_ = 0;
  std::optional<FrameSet> first_;
};

FakeGvCameras::FakeGvCameras(FrameSource* source, const FakeGvCamerasOptions& options)
    : impl_(std::make_unique<Impl>(source, options)) {}
FakeGvCameras::~FakeGvCameras() = default;
void FakeGvCameras::Serve(const std::atomic<bool>* stop) { impl_->Serve(stop); }
FakeGvCamerasStats FakeGvCameras::stats() const { return impl_->stats(); }

}  // namespace mocap::capture
