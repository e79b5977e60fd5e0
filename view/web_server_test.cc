// The viewer's server over real sockets on loopback: the page's files and nothing outside them,
// the owner's /api/ answers, a port in use refused by name (the live feed: live_feed_test.cc).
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
#include "view/web_test_support.h"

namespace mocap::view {
namespace {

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

}  // namespace
}  // namespace mocap::view
