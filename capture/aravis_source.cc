#include "capture/aravis_source.h"

#include <arpa/inet.h>
#include <arv.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

#include "core/error.h"

namespace mocap::capture {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

const char* StatusName(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return "success";
    case ARV_BUFFER_STATUS_CLEARED:
      return "cleared";
    case ARV_BUFFER_STATUS_TIMEOUT:
      return "timeout (packets missing at the frame's deadline)";
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return "missing packets";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return "wrong packet id";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return "size mismatch (the image is larger than the buffer)";
    case ARV_BUFFER_STATUS_FILLING:
      return "still filling";
    case ARV_BUFFER_STATUS_ABORTED:
      return "aborted";
    default:
      return "unknown status";
  }
}

// Which device answers a GVCP discovery command unicast to `address`'s control port within
// `timeout_ms`: its current IP address, or empty when none answers. Asked before connecting:
// connecting (arv_camera_new) where nothing answers blocks for Aravis's GVCP retries (seconds),
// which would keep a camera that comes back waiting; and a device that answers for an address
// it does not hold is not the camera the rig names.
std::string WhoAnswersGvcp(const std::string& address, int timeout_ms) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return address;  // cannot tell: let Aravis try
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(3956);
  if (inet_pton(AF_INET, address.c_str(), &to.sin_addr) != 1) {
    close(fd);
    return address;
  }
  // GVCP header: key 0x42, flags (ack wanted, broadcast ack allowed), DISCOVERY_CMD, length 0, id.
  const uint8_t discovery[8] = {0x42, 0x11, 0x00, 0x02, 0x00, 0x00, 0x00, 0x01};
  std::string who;
  if (sendto(fd, discovery, sizeof discovery, 0, reinterpret_cast<const sockaddr*>(&to),
             sizeof to) == sizeof discovery) {
    pollfd p{fd, POLLIN, 0};
    uint8_t reply[1024];
    // The ack: 8 header bytes (status, DISCOVERY_ACK 0x0003, length, id), then the device's
    // bootstrap registers 0x0000-0x00f7, whose 0x0024 is its current IPv4 address.
    if (poll(&p, 1, timeout_ms) == 1) {
      const ssize_t n = recv(fd, reply, sizeof reply, 0);
      if (n >= 8 + 0x28 && reply[2] == 0x00 && reply[3] == 0x03) {
        char text[INET_ADDRSTRLEN];
        inet_ntop(AF_INET, reply + 8 + 0x24, text, sizeof text);
        who = text;
      }
    }
  }
  close(fd);
  return who;
}

// Takes a GError's message and frees it; empty when there was none.
std::string Take(GError** error) {
  if (*error == nullptr) return {};
  std::string m = (*error)->message;
  g_clear_error(error);
  return m;
}

}  // namespace

// One camera's connection: owned by its capture thread; the fields under `mutex` are read by
// the assembler and the trigger loop.
struct CameraLink {
  LiveCamera config;
  int index = 0;
  ArvCamera* camera = nullptr;  // the capture thread's; the trigger loop uses it under `mutex`
  ArvStream* stream = nullptr;
  std::atomic<bool> control_lost{false};
  Clock::time_point last_frame;
  std::mutex mutex;
  CameraLinkStats stats;
  // First frame id delivered since this (re)connection; a set older than that is not expected
  // from this camera. max(): nothing delivered yet.
  int64_t first_id = std::numeric_limits<int64_t>::max();
  int64_t last_id = std::numeric_limits<int64_t>::min();
};

class AravisSource::Impl {
 public:
  Impl(const LiveRig& rig, int64_t max_sets, const std::atomic<bool>* stop)
      : rig_(rig), max_sets_(max_sets), external_stop_(stop) {
    links_.reserve(rig.cameras.size());
    for (size_t k = 0; k < rig.cameras.size(); ++k) {
      auto link = std::make_unique<CameraLink>();
      link->config = rig.cameras[k];
      link->index = static_cast<int>(k);
      link->stats.name = rig.cameras[k].name;
      links_.push_back(std::move(link));
    }
    started_at_ = Clock::now();
    last_any_frame_ = started_at_;
    for (auto& link : links_) threads_.emplace_back([this, l = link.get()] { CaptureLoop(l); });
    if (rig.trigger == TriggerMode::kSoftware) threads_.emplace_back([this] { TriggerLoop(); });
  }

  ~Impl() {
    Stop();
    for (std::thread& t : threads_) t.join();
    for (auto& link : links_) Disconnect(link.get());
  }

  void Stop() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    ready_.notify_all();
  }

  int num_cameras() const { return static_cast<int>(links_.size()); }

  AravisStats stats() {
    std::lock_guard lock(mutex_);
    AravisStats s = stats_;
    for (auto& link : links_) {
      std::lock_guard l(link->mutex);
      s.cameras.push_back(link->stats);
    }
    return s;
  }

  bool WaitForCameras(double timeout_s, std::string* missing) {
    const auto t0 = Clock::now();
    while (true) {
      std::string who;
      for (auto& link : links_) {
        std::lock_guard l(link->mutex);
        if (!link->stats.connected) {
          const std::string at =
              link->config.address.empty() ? "serial " + link->config.serial : link->config.address;
          who += (who.empty() ? "" : ", ") + link->config.name + " at " + at +
                 (link->stats.last_problem.empty() ? "" : " (" + link->stats.last_problem + ")");
        }
      }
      if (who.empty()) return true;
      if (SecondsSince(t0) > timeout_s) {
        if (missing) *missing = who;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  std::optional<FrameSet> Next() {
    std::unique_lock lock(mutex_);
    if (!started_ && !Start(lock)) return std::nullopt;
    while (true) {
      if (stop_ || (external_stop_ && external_stop_->load())) return std::nullopt;
      if (max_sets_ > 0 && next_id_ >= start_id_ + max_sets_) {
        stop_ = true;  // done: the capture threads end (a camera going quiet now is no loss)
        return std::nullopt;
      }
      if (rig_.end_after_s > 0 && SecondsSince(last_any_frame_) > rig_.end_after_s)
        return std::nullopt;
      while (!pending_.empty() && pending_.begin()->first < next_id_)
        pending_.erase(pending_.begin());
      if (!pending_.empty()) {
        auto it = pending_.begin();
        const int64_t id = it->first;
        bool complete = true, skipped = false;
        for (auto& link : links_) {
          std::lock_guard l(link->mutex);
          if (!link->stats.connected || link->first_id > id) continue;  // not expected for this set
          if (it->second.count(link->index)) continue;
          complete = false;
          if (link->last_id > id) skipped = true;  // it has gone past this set: never coming
        }
        if (complete || skipped) {
          next_id_ = id + 1;
          if (skipped) {
            ++stats_.incomplete_sets;
            pending_.erase(it);
            continue;
          }
          FrameSet set;
          set.frame_id = id;
          set.timestamp_s = id / rig_.fps;
          for (auto& [camera, frame] : it->second) set.frames.push_back(std::move(frame));
          pending_.erase(it);
          ++stats_.sets;
          return set;
        }
      }
      ready_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }

 private:
  // The first set: waits until every camera has delivered a frame (or lost_after_s past the
  // first one that did), and starts at the newest first frame, so that the first sets are whole.
  bool Start(std::unique_lock<std::mutex>& lock) {
    std::optional<Clock::time_point> first_seen;
    while (!stop_ && !(external_stop_ && external_stop_->load())) {
      int delivered = 0;
      int64_t newest_first = std::numeric_limits<int64_t>::min();
      for (auto& link : links_) {
        std::lock_guard l(link->mutex);
        if (link->first_id == std::numeric_limits<int64_t>::max()) continue;
        ++delivered;
        newest_first = std::max(newest_first, link->first_id);
      }
      if (delivered > 0 && !first_seen) first_seen = Clock::now();
      if (delivered == num_cameras() ||
          (first_seen && SecondsSince(*first_seen) > rig_.lost_after_s)) {
        started_ = true;
        start_id_ = next_id_ = newest_first;
        return true;
      }
      if (rig_.end_after_s > 0 && SecondsSince(started_at_) > rig_.end_after_s + 10) return false;
      ready_.wait_for(lock, std::chrono::milliseconds(20));
    }
    return false;
  }

  void Deliver(CameraLink* link, Frame frame) {
    {
      // Lock order: the assembler, then a link (as Next()).
      std::lock_guard lock(mutex_);
      last_any_frame_ = Clock::now();
      const bool late = started_ && frame.frame_id < next_id_;
      {
        std::lock_guard l(link->mutex);
        ++link->stats.frames;
        // A camera delivers in order: from its first frame on (late or not: one that came back
        // behind the others) every set is to wait for it.
        link->first_id = std::min(link->first_id, frame.frame_id);
        link->last_id = std::max(link->last_id, frame.frame_id);
      }
      if (late) {
        ++stats_.late_frames;
      } else {
        // A repeated frame id (a camera that sent one frame twice) keeps the first.
        pending_[frame.frame_id].emplace(link->index, std::move(frame));
        // Bounded: a camera far ahead of a stalled one cannot grow this without end.
        while (pending_.size() > kMaxPending) {
          next_id_ = std::max(next_id_, pending_.begin()->first + 1);
          ++stats_.incomplete_sets;
          pending_.erase(pending_.begin());
        }
      }
    }
    ready_.notify_all();
  }

  bool Connect(CameraLink* link) {
    GError* error = nullptr;
    const std::string id =
        link->config.address.empty() ? link->config.serial : link->config.address;
    if (!link->config.address.empty()) {
      const std::string who = WhoAnswersGvcp(link->config.address, 200);
      if (who != link->config.address) {
        std::lock_guard l(link->mutex);
        link->stats.last_problem =
            who.empty() ? "no answer at " + id : id + " is answered by the device at " + who;
        return false;
      }
    }
    ArvCamera* camera = arv_camera_new(id.c_str(), &error);
    std::string problem = Take(&error);
    if (camera == nullptr) {
      std::lock_guard l(link->mutex);
      link->stats.last_problem = "not found at " + id + (problem.empty() ? "" : ": " + problem);
      return false;
    }
    auto check = [&](const char* what) {
      std::string m = Take(&error);
      if (!m.empty() && problem.empty()) problem = std::string(what) + ": " + m;
    };
    arv_camera_set_acquisition_mode(camera, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
    check("AcquisitionMode");
    arv_camera_set_pixel_format(camera, ARV_PIXEL_FORMAT_MONO_8, &error);
    check("PixelFormat Mono8");
    if (link->config.width > 0 && link->config.height > 0) {
      arv_camera_set_region(camera, 0, 0, link->config.width, link->config.height, &error);
      check("region");
    }
    if (arv_camera_is_gv_device(camera)) {
      arv_camera_gv_set_packet_size(camera, rig_.packet_size, &error);
      check("GevSCPSPacketSize");
      // A plain UDP socket per stream. With privileges Aravis would read the stream through a
      // packet socket that sees every packet on the interface until its port filter is in
      // place: streams starting at the same time on one host then took in each other's first
      // frames (seen with the fake cameras on loopback).
      arv_camera_gv_set_stream_options(camera, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    }
    if (rig_.exposure_us >= 0) {
      arv_camera_set_exposure_time(camera, rig_.exposure_us, &error);
      check("ExposureTime");
    }
    if (rig_.gain_db >= 0) {
      arv_camera_set_gain(camera, rig_.gain_db, &error);
      check("Gain");
    }
    if (rig_.trigger == TriggerMode::kFreeRun) {
      arv_camera_clear_triggers(camera, &error);
      check("TriggerMode Off");
      arv_camera_set_frame_rate(camera, rig_.AcquisitionFps(), &error);
      check("AcquisitionFrameRate");
    } else {
      arv_camera_set_trigger(camera, rig_.trigger == TriggerMode::kSoftware ? "Software" : "Line1",
                             &error);
      check("trigger");
    }
    int width = 0, height = 0, x = 0, y = 0;
    arv_camera_get_region(camera, &x, &y, &width, &height, &error);
    check("region");
    if (problem.empty() && link->config.width > 0 &&
        (width != link->config.width || height != link->config.height)) {
      problem = "region is " + std::to_string(width) + "x" + std::to_string(height) +
                ", the rig file asks " + std::to_string(link->config.width) + "x" +
                std::to_string(link->config.height);
    }
    ArvStream* stream =
        problem.empty() ? arv_camera_create_stream(camera, nullptr, nullptr, &error) : nullptr;
    check("stream");
    if (stream != nullptr && ARV_IS_GV_STREAM(stream)) {
      // The kernel's default UDP buffer holds less than one frame: without this, frames fail.
      g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                   rig_.socket_buffer_bytes, "packet-resend", ARV_GV_STREAM_PACKET_RESEND_NEVER,
                   nullptr);
    }
    if (stream != nullptr) {
      const guint payload = arv_camera_get_payload(camera, &error);
      check("PayloadSize");
      for (int i = 0; i < 16; ++i) {
        ArvBuffer* b = arv_buffer_new(payload, nullptr);
        std::memset(const_cast<void*>(arv_buffer_get_data(b, nullptr)), 0xEE, payload);
        arv_stream_push_buffer(stream, b);
      }
      arv_camera_start_acquisition(camera, &error);
      check("AcquisitionStart");
    }
    if (!problem.empty()) {
      if (stream) g_object_unref(stream);
      g_object_unref(camera);
      std::lock_guard l(link->mutex);
      link->stats.last_problem = link->config.name + " at " + id + ": " + problem;
      return false;
    }
    link->control_lost = false;
    g_signal_connect(arv_camera_get_device(camera), "control-lost",
                     G_CALLBACK(+[](ArvDevice*, gpointer data) {
                       static_cast<CameraLink*>(data)->control_lost = true;
                     }),
                     link);
    std::lock_guard l(link->mutex);
    link->camera = camera;
    link->stream = stream;
    link->stats.connected = true;
    link->first_id = std::numeric_limits<int64_t>::max();
    link->last_frame = Clock::now();
    return true;
  }

  void Disconnect(CameraLink* link) {
    ArvCamera* camera;
    ArvStream* stream;
    {
      std::lock_guard l(link->mutex);
      camera = link->camera;
      stream = link->stream;
      link->camera = nullptr;
      link->stream = nullptr;
      link->stats.connected = false;
    }
    if (camera == nullptr) return;
    GError* error = nullptr;
    arv_camera_stop_acquisition(camera, &error);  // fails when the camera is gone: nothing to do
    g_clear_error(&error);
    g_signal_handlers_disconnect_by_data(arv_camera_get_device(camera), link);
    if (stream) g_object_unref(stream);
    g_object_unref(camera);
  }

  bool Stopping() {
    std::lock_guard lock(mutex_);
    return stop_;
  }

  void CaptureLoop(CameraLink* link) {
    bool ever_connected = false;
    while (!Stopping()) {
      if (link->stream == nullptr) {
        if (Connect(link)) {
          if (ever_connected) {
            std::lock_guard l(link->mutex);
            ++link->stats.reconnects;
          }
          ever_connected = true;
          continue;
        }
        // Sleep in short steps so that Stop() is quick.
        const auto t0 = Clock::now();
        while (!Stopping() && SecondsSince(t0) < rig_.reconnect_every_s)
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      ArvBuffer* buffer = arv_stream_timeout_pop_buffer(link->stream, 50000);
      if (buffer == nullptr) {
        if (link->control_lost || SecondsSince(link->last_frame) > rig_.lost_after_s) {
          {
            std::lock_guard l(link->mutex);
            ++link->stats.losses;
            link->stats.last_problem =
                link->control_lost ? "control lost (no heartbeat answer)"
                                   : "no frame for " + std::to_string(rig_.lost_after_s) + " s";
          }
          Disconnect(link);
          ready_.notify_all();  // sets waiting on this camera alone can go on
        }
        continue;
      }
      const ArvBufferStatus status = arv_buffer_get_status(buffer);
      size_t size = 0;
      const void* data =
          status == ARV_BUFFER_STATUS_SUCCESS ? arv_buffer_get_data(buffer, &size) : nullptr;
      const bool image =
          data != nullptr && arv_buffer_get_payload_type(buffer) == ARV_BUFFER_PAYLOAD_TYPE_IMAGE;
      const int width = image ? arv_buffer_get_image_width(buffer) : 0,
                height = image ? arv_buffer_get_image_height(buffer) : 0;
      if (image && width > 0 && height > 0 && size >= static_cast<size_t>(width) * height) {
        Frame frame;
        frame.camera = link->index;
        frame.frame_id = std::llround(arv_buffer_get_timestamp(buffer) * 1e-9 * rig_.fps);
        frame.timestamp_s = frame.frame_id / rig_.fps;
        frame.arrival_s = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
        frame.image = Image(width, height);
        std::memcpy(frame.image.pixels.data(), data, frame.image.pixels.size());
        link->last_frame = Clock::now();
        arv_stream_push_buffer(link->stream, buffer);
        Deliver(link, std::move(frame));
      } else {
        {
          std::lock_guard l(link->mutex);
          // Aravis hands back a few unfilled buffers as a stream starts: counted apart.
          ++(link->first_id == std::numeric_limits<int64_t>::max()
                 ? link->stats.bad_buffers_at_start
                 : link->stats.bad_buffers);
          link->stats.last_problem = std::string("buffer ") + StatusName(status);
        }
        arv_stream_push_buffer(link->stream, buffer);
      }
    }
  }

  // Software trigger: one trigger to every connected camera per frame period.
  void TriggerLoop() {
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / rig_.AcquisitionFps()));
    auto next = Clock::now();
    while (!Stopping()) {
      for (auto& link : links_) {
        std::lock_guard l(link->mutex);
        if (link->camera == nullptr) continue;
        GError* error = nullptr;
        arv_camera_software_trigger(link->camera, &error);
        g_clear_error(&error);
      }
      next += period;
      std::this_thread::sleep_until(next);
    }
  }

  static constexpr size_t kMaxPending = 256;
  LiveRig rig_;
  int64_t max_sets_;
  const std::atomic<bool>* external_stop_;
  std::vector<std::unique_ptr<CameraLink>> links_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;  // the assembler: pending_, next_id_, stats_, stop_
  std::condition_variable ready_;
  bool stop_ = false;
  bool started_ = false;
  int64_t start_id_ = 0, next_id_ = 0;
  std::map<int64_t, std::map<int, Frame>> pending_;
  AravisStats stats_;
  Clock::time_point started_at_, last_any_frame_;
};

AravisSource::AravisSource(const LiveRig& rig, int64_t max_sets, const std::atomic<bool>* stop)
    : impl_(std::make_unique<Impl>(rig, max_sets, stop)) {}
AravisSource::~AravisSource() = default;
std::optional<FrameSet> AravisSource::Next() { return impl_->Next(); }
int AravisSource::num_cameras() const { return impl_->num_cameras(); }
void AravisSource::Stop() { impl_->Stop(); }
AravisStats AravisSource::stats() const { return impl_->stats(); }
bool AravisSource::WaitForCameras(double timeout_s, std::string* missing) {
  return impl_->WaitForCameras(timeout_s, missing);
}

nlohmann::json CaptureMetrics(const AravisStats& stats) {
  nlohmann::json j;
  j["sets"] = stats.sets;
  j["incomplete_sets"] = stats.incomplete_sets;
  j["late_frames"] = stats.late_frames;
  for (const CameraLinkStats& c : stats.cameras) {
    j["cameras"].push_back({{"name", c.name},
                            {"frames", c.frames},
                            {"bad_buffers", c.bad_buffers},
                            {"bad_buffers_at_start", c.bad_buffers_at_start},
                            {"losses", c.losses},
                            {"reconnects", c.reconnects},
                            {"last_problem", c.last_problem}});
  }
  return j;
}

}  // namespace mocap::capture
