// The viewer's server over real sockets on loopback: the page's files and nothing outside them,
// the owner's /api/ answers, a port in use refused by name; the live feed's WebSocket through
// civetweb's own client: frames reach the page, hostile messages are refused and counted.
#include "view/web_server.h"

#include <arpa/inet.h>
#include <civetweb.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "core/error.h"
#include "sim/studio.h"
#include "view/live_feed.h"

namespace mocap::view {
namespace {

namespace fs = std::filesystem;

std::string PageDir() {
  const std::string dir = testing::TempDir() + "/view_page_" + std::to_string(::getpid());
  fs::create_directories(dir + "/three");
  std::ofstream(dir + "/index.html") << "<!doctype html><title>mocap</title>";
  std::ofstream(dir + "/viewer.js") << "export const x = 1;";
  std::ofstream(dir + "/../secret.txt") << "not for the page";
  return dir;
}

// One HTTP/1.1 GET over a plain socket: the status line's code and the body.
std::pair<int, std::string> Get(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return {-1, ""};
  }
  const std::string request =
      "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  (void)!write(fd, request.data(), request.size());
  std::string response;
  char buffer[4096];
  for (ssize_t n; (n = read(fd, buffer, sizeof buffer)) > 0;)
    response.append(buffer, static_cast<size_t>(n));
  close(fd);
  const size_t body = response.find("\r\n\r\n");
  if (response.size() < 12 || body == std::string::npos) return {-1, response};
  return {std::stoi(response.substr(9, 3)), response.substr(body + 4)};
}

TEST(WebServer, ServesThePageAndTheApiAndNothingOutsideThem) {
  WebServerOptions o;
  o.port = 0;
  o.page_dir = PageDir();
  WebServer server(o, [](const HttpRequest& r) -> std::optional<HttpReply> {
    if (r.path == "/api/echo") return HttpReply{200, "text/plain", "query=" + r.query};
    if (r.path == "/api/bad") throw InputError("frame 'x': not a number");
    return std::nullopt;
  });
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  EXPECT_EQ(Get(server.port(), "/"),
            std::make_pair(200, std::string("<!doctype html><title>mocap</title>")));
  EXPECT_EQ(Get(server.port(), "/viewer.js").second, "export const x = 1;");
  EXPECT_EQ(Get(server.port(), "/api/echo?frame=3").second, "query=frame=3");
  const auto bad = Get(server.port(), "/api/bad");
  EXPECT_EQ(bad.first, 400);
  EXPECT_NE(bad.second.find("frame 'x': not a number"), std::string::npos);
  EXPECT_EQ(Get(server.port(), "/api/nothing").first, 404);
  EXPECT_EQ(Get(server.port(), "/missing.js").first, 404);
  for (const char* escape : {"/../secret.txt", "/%2e%2e/secret.txt", "/three/../../secret.txt"}) {
    const auto r = Get(server.port(), escape);
    EXPECT_NE(r.first, 200) << escape;
    EXPECT_EQ(r.second.find("not for the page"), std::string::npos) << escape;
  }
}

TEST(WebServer, APortInUseOrAFolderWithoutThePageIsRefusedByName) {
  WebServerOptions o;
  o.port = 0;
  o.page_dir = PageDir();
  WebServer first(o, [](const HttpRequest&) { return std::nullopt; });
  o.port = first.port();
  try {
    WebServer second(o, [](const HttpRequest&) { return std::nullopt; });
    FAIL() << "two servers on port " << o.port;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--port " + std::to_string(o.port) + ": cannot listen"),
              std::string::npos)
        << e.what();
  }
  o.port = 0;
  o.host = "192.0.2.1";  // TEST-NET-1: no address of this machine
  EXPECT_THROW(WebServer(o, [](const HttpRequest&) { return std::nullopt; }), InputError);
  o.host = "127.0.0.1";
  o.page_dir = testing::TempDir() + "/no_page_here";
  EXPECT_THROW(WebServer(o, [](const HttpRequest&) { return std::nullopt; }), InputError);
  // The first still serves.
  EXPECT_EQ(Get(first.port(), "/").first, 200);
}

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
