#include "apps/view_command.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "view/capture_folder.h"
#include "view/web_server.h"

namespace mocap::apps {
namespace {

// A query's integer parameter (?camera=2&frame=130); InputError naming it otherwise.
int64_t QueryInt(const std::string& query, const std::string& key) {
  std::stringstream in(query);
  std::string pair;
  while (std::getline(in, pair, '&')) {
    if (pair.rfind(key + "=", 0) != 0) continue;
    const std::string text = pair.substr(key.size() + 1);
    try {
      size_t used = 0;
      const long long v = std::stoll(text, &used);
      if (used == text.size()) return v;
    } catch (const std::exception&) {
    }
    throw InputError(key + " '" + text + "': not an integer");
  }
  throw InputError("the query has no " + key);
}

std::optional<view::HttpReply> Answer(const view::CaptureFolder& folder,
                                      const std::string& document, const view::HttpRequest& r) {
  if (r.path == "/api/capture.json") return view::HttpReply{200, "application/json", document};
  if (r.path == "/api/camera") {
    const nlohmann::json v = view::CameraView(folder, static_cast<int>(QueryInt(r.query, "camera")),
                                              QueryInt(r.query, "frame"));
    return view::HttpReply{200, "application/json", v.dump()};
  }
  const std::string prefix = "/api/files/";
  if (r.path.rfind(prefix, 0) == 0) {
    const std::string name = r.path.substr(prefix.size());
    // Only the pictures the folder listed: no other path of the machine is reachable.
    if (std::find(folder.pictures.begin(), folder.pictures.end(), name) == folder.pictures.end())
      return std::nullopt;
    std::ifstream in(folder.dir + "/" + name, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    return view::HttpReply{200, "image/png", body.str()};
  }
  return std::nullopt;
}

}  // namespace

std::string NonLoopbackWarning(const std::string& host) {
  if (host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0)
    return "";
  return "serving on " + host +
         ": anyone who can reach this machine on that port can see the capture (and, live, start "
         "and stop recording); the default is 127.0.0.1";
}

int View(const ViewArgs& a, const std::atomic<bool>* stop) {
  const view::CaptureFolder folder = view::LoadCaptureFolder(a.dir);
  const std::string document = folder.document.dump();
  view::WebServerOptions o;
  o.host = a.host;
  o.port = a.port;
  o.page_dir = view::InstalledPageDir();
  if (const std::string w = NonLoopbackWarning(a.host); !w.empty())
    std::fprintf(stderr, "mocap view: warning: %s\n", w.c_str());
  view::WebServer server(o,
                         [&](const view::HttpRequest& r) { return Answer(folder, document, r); });
  std::printf("mocap view: %s (%s, %zu frames, %zu markers, %zu cameras) at %s\n", a.dir.c_str(),
              folder.kind.c_str(), folder.markers.frames.size(), folder.markers.labels.size(),
              folder.rig ? folder.rig->cameras.size() : 0, server.url().c_str());
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  while (!(stop && stop->load())) {
    if (a.seconds > 0 && std::chrono::steady_clock::now() - t0 > std::chrono::seconds(a.seconds))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return 0;
}

}  // namespace mocap::apps
