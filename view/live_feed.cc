#include "view/live_feed.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/number_text.h"
#include "view/capture_folder.h"

namespace mocap::view {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
nlohmann::json Refusal(const std::string& why) { return {{"type", "error"}, {"message", why}}; }

}  // namespace

std::string LiveUpdateJson(const LiveUpdate& u, const recon::Rig& rig) {
  nlohmann::json positions = nlohmann::json::array(), states = nlohmann::json::array();
  for (const io::MarkerSample& m : u.markers.markers) {
    const bool missing = m.state == io::MarkerSampleState::kMissing;
    for (int axis = 0; axis < 3; ++axis)
      positions.push_back(missing ? nlohmann::json(nullptr)
                                  : nlohmann::json(RoundedToMicrometre(m.position_m[axis])));
    states.push_back(static_cast<int>(m.state));
  }
  nlohmann::json centres = nlohmann::json::array();
  for (const Eigen::Vector3d& c : u.joint_centres) {
    for (int axis = 0; axis < 3; ++axis) centres.push_back(RoundedToMicrometre(c[axis]));
  }
  nlohmann::json blobs = nlohmann::json::array();
  for (const auto& camera : u.blobs) {
    nlohmann::json points = nlohmann::json::array();
    for (const Eigen::Vector2d& p : camera)
      points.push_back({std::round(p.x() * 100) / 100, std::round(p.y() * 100) / 100});
    blobs.push_back(std::move(points));
  }
  nlohmann::json projected = nlohmann::json::array();
  for (const recon::RigCamera& c : rig.cameras) {
    nlohmann::json pixels = nlohmann::json::array();
    for (size_t k = 0; k < u.markers.markers.size(); ++k) {
      const io::MarkerSample& m = u.markers.markers[k];
      if (m.state == io::MarkerSampleState::kMissing) continue;
      const std::optional<Eigen::Vector2d> p = c.Project(m.position_m);
      if (!p || p->x() < -0.5 || p->y() < -0.5 || p->x() > c.intrinsics.width - 0.5 ||
          p->y() > c.intrinsics.height - 0.5)
        continue;
      pixels.push_back({k, std::round(p->x() * 100) / 100, std::round(p->y() * 100) / 100});
    }
    projected.push_back(std::move(pixels));
  }
  return nlohmann::json{{"type", "frame"},        {"frame", u.frame_id},    {"time", u.timestamp_s},
                        {"positions", positions}, {"states", states},       {"centres", centres},
                        {"blobs", blobs},         {"projected", projected}, {"status", u.status}}
      .dump();
}

LiveFeed::LiveFeed(const LiveFeedOptions& options, const recon::Rig& rig,
                   std::vector<std::string> labels)
    : options_(options),
      rig_(rig),
      document_({{"live", true},
                 {"kind", "live"},
                 {"name", "live"},
                 {"fps", rig.fps},
                 {"firstFrame", 0},
                 {"frameCount", 0},
                 {"labels", labels},
                 {"markers", nullptr},
                 {"truth", nullptr},
                 {"figure", FigureTreeJson()},
                 {"cameras", CamerasJson(rig)},
                 {"camerasFrom", "the live rig's calibration"},
                 {"metrics", nullptr},
                 {"metricsFile", ""},
                 {"pictures", nlohmann::json::array()},
                 {"hasDetections", true}}),
      period_s_(1.0 / std::max(1.0, options.display_hz)),
      server_(
          options.server,
          [this](const HttpRequest& r) -> std::optional<HttpReply> {
            if (r.path == "/api/capture.json")
              return HttpReply{200, "application/json", document_.dump()};
            return std::nullopt;
          },
          [this](const std::string& text) { return OnMessage(text); }),
      sender_([this] { SendLoop(); }) {}

LiveFeed::~LiveFeed() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  sender_.join();
}

bool LiveFeed::Due() { return DueAt(NowS()); }

bool LiveFeed::DueAt(double now) {
  if (now < next_due_s_) return false;
  // On the display's clock, not the last send's: no drift below the rate; a pause restarts it.
  next_due_s_ = now - next_due_s_ > period_s_ ? now + period_s_ : next_due_s_ + period_s_;
  return true;
}

void LiveFeed::Publish(LiveUpdate update) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = std::move(update);
  }
  wake_.notify_one();
}

std::optional<bool> LiveFeed::TakeRecordRequest() {
  const int r = record_request_.exchange(-1);
  if (r < 0) return std::nullopt;
  return r == 1;
}

std::string LiveFeed::OnMessage(const std::string& text) {
  const auto refuse = [this](const std::string& why) {
    const int64_t n = ++refused_;
    if (n <= 5) std::fprintf(stderr, "mocap live --web: refused a page message: %s\n", why.c_str());
    if (n == 5)
      std::fprintf(stderr,
                   "mocap live --web: (further refusals only counted, in live_metrics.json)\n");
    return Refusal(why).dump();
  };
  const nlohmann::json m = nlohmann::json::parse(text, nullptr, false);
  if (m.is_discarded()) return refuse("not JSON (" + std::to_string(text.size()) + " bytes)");
  if (!m.is_object() || !m.contains("type") || !m["type"].is_string())
    return refuse("not an object with a \"type\" string");
  if (m["type"] != "record")
    return refuse("unknown type '" + m["type"].get<std::string>() + "' (known: record)");
  if (!m.contains("on") || !m["on"].is_boolean())
    return refuse("record: \"on\" must be true or false");
  record_request_ = m["on"].get<bool>() ? 1 : 0;
  return nlohmann::json{{"type", "ack"}, {"record", m["on"]}}.dump();
}

void LiveFeed::SendLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] { return stopping_ || pending_.has_value(); });
    if (stopping_) return;
    LiveUpdate update = std::move(*pending_);
    pending_.reset();
    lock.unlock();
    if (server_.clients() > 0) {
      server_.Broadcast(LiveUpdateJson(update, rig_));
      ++sent_;
    }
    lock.lock();
  }
}

}  // namespace mocap::view
