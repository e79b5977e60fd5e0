// The live feed (view/live_feed.h) over a real WebSocket on loopback, through civetweb's own
// client: the capture's fixed part served, frames decimated to the display's rate reach the
// page, hostile messages are refused and counted, a record request reaches the pipeline.

#include "view/live_feed.h"

#include <civetweb.h>
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <thread>

#include "sim/studio.h"
#include "view/web_test_support.h"

namespace mocap::view {
namespace {

// What a WebSocket client of the feed has been sent.
struct Inbox {
  std::mutex mutex;
  std::vector<std::string> messages;
  size_t Count() {
    std::lock_guard<std::mutex> lock(mutex);
    return messages.size();
  }
};

int OnClientData(mg_connection*, int flags, char* data, size_t size, void* inbox) {
  if ((flags & 0xf) == MG_WEBSOCKET_OPCODE_TEXT) {
    auto* box = static_cast<Inbox*>(inbox);
    std::lock_guard<std::mutex> lock(box->mutex);
    box->messages.emplace_back(data, size);
  }
  return 1;
}

bool WaitFor(const std::function<bool()>& done) {
  for (int i = 0; i < 500 && !done(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return done();
}

TEST(LiveFeed, FramesReachThePageAndHostileMessagesAreRefusedAndCounted) {
  LiveFeedOptions o;
  o.server.port = 0;
  o.server.page_dir = PageDir();
  o.display_hz = 50;
  const recon::Rig rig = sim::MakeRingRig({});
  LiveFeed feed(o, rig, {"A", "B"});
  const int port = std::stoi(feed.url().substr(feed.url().rfind(':') + 1));
  const nlohmann::json doc = nlohmann::json::parse(Get(port, "/api/capture.json").second);
  EXPECT_EQ(doc["live"], true);
  EXPECT_EQ(doc["labels"], nlohmann::json::array({"A", "B"}));
  EXPECT_EQ(doc["cameras"].size(), rig.cameras.size());

  Inbox inbox;
  char error[256] = {};
  mg_connection* client = mg_connect_websocket_client(
      "127.0.0.1", port, 0, error, sizeof error, "/ws", nullptr, OnClientData, nullptr, &inbox);
  ASSERT_NE(client, nullptr) << error;
  ASSERT_TRUE(WaitFor([&] { return feed.clients() == 1; }));

  // Hostile or malformed: each refused with a reason, the feed goes on.
  const std::vector<std::string> hostile = {"{{{",
                                            "[1,2]",
                                            R"({"type": 7})",
                                            R"({"type": "explode"})",
                                            R"({"type": "record", "on": "yes"})",
                                            std::string(100000, 'x'),
                                            std::string("\xff\xfe\x00\x01", 4)};
  for (const std::string& m : hostile)
    mg_websocket_client_write(client, MG_WEBSOCKET_OPCODE_TEXT, m.data(), m.size());
  ASSERT_TRUE(WaitFor([&] { return inbox.Count() >= hostile.size(); }));
  EXPECT_EQ(feed.messages_refused(), static_cast<int64_t>(hostile.size()));
  for (size_t i = 0; i < hostile.size(); ++i) {
    const nlohmann::json r = nlohmann::json::parse(inbox.messages[i]);
    EXPECT_EQ(r["type"], "error") << inbox.messages[i];
    EXPECT_FALSE(r["message"].get<std::string>().empty());
  }
  EXPECT_FALSE(feed.TakeRecordRequest().has_value());
  const std::string record = R"({"type": "record", "on": true})";
  mg_websocket_client_write(client, MG_WEBSOCKET_OPCODE_TEXT, record.data(), record.size());
  ASSERT_TRUE(WaitFor([&] { return inbox.Count() > hostile.size(); }));
  EXPECT_EQ(feed.TakeRecordRequest(), std::optional<bool>(true));
  EXPECT_FALSE(feed.TakeRecordRequest().has_value());

  // Decimated to the display's rate: of frames offered at 262 fps for 2 s (on the clock the
  // feed is given), 100 are due at 50 Hz; the last one published reaches the client whole.
  int due = 0;
  LiveUpdate u;
  u.markers.markers.resize(2);
  u.markers.markers[0].state = io::MarkerSampleState::kMeasured;
  u.markers.markers[0].position_m = Eigen::Vector3d(0.1234567, -0.5, 1.25);
  for (int frame = 0; frame < 524; ++frame) {
    if (!feed.DueAt(1000.0 + frame / 262.0)) continue;
    ++due;
    u.frame_id = due;
    feed.Publish(u);
  }
  EXPECT_NEAR(due, 100, 1);
  ASSERT_TRUE(WaitFor([&] {
    std::lock_guard<std::mutex> lock(inbox.mutex);
    return nlohmann::json::parse(inbox.messages.back()).value("frame", -1) == due;
  }));
  const nlohmann::json last = nlohmann::json::parse(inbox.messages.back());
  EXPECT_EQ(last["type"], "frame");
  EXPECT_NEAR(last["positions"][0].get<double>(), 0.1234567, 1e-6);
  EXPECT_TRUE(last["positions"][3].is_null());
  EXPECT_EQ(last["states"], nlohmann::json::array({1, 0}));
  mg_close_connection(client);
  EXPECT_TRUE(WaitFor([&] { return feed.clients() == 0; }));
}

}  // namespace
}  // namespace mocap::view
