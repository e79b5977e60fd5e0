#pragma once
// The viewer's HTTP and WebSocket server (civetweb): the page's own files from one folder, the
// owner's answers under /api/, and WebSocket clients on /ws that the owner broadcasts to and
// hears from. Bound to loopback unless another host is asked for.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace mocap::view {

struct WebServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;       // 0: any free port (port() says which)
  std::string page_dir;  // the page's files (index.html, viewer.js, three/...)
};

struct HttpRequest {
  std::string path;   // e.g. /api/capture.json
  std::string query;  // after '?', undecoded
};

struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

class WebServer {
 public:
  // /api/... requests; nullopt: 404.
  using ApiHandler = std::function<std::optional<HttpReply>(const HttpRequest&)>;
  // A client's text message, handled on a thread of the server's own, one message at a time
  // (at most 256 waiting); what it returns is sent back to that client (empty: nothing).
  using MessageHandler = std::function<std::string(const std::string& message)>;

  // Listens at once. InputError naming host and port when it cannot (in use, not an address of
  // this machine), or when page_dir has no index.html.
  WebServer(const WebServerOptions& options, ApiHandler api, MessageHandler on_message = nullptr);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  int port() const;
  std::string url() const;  // http://host:port/
  // Sends `text` to every WebSocket client, one after another (a slow client delays the others,
  // never the caller's pipeline: call it from a thread of its own). Returns how many got it.
  int Broadcast(const std::string& text);
  int clients() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The folder of the page's files installed beside the running program (<bin>/web), or
// MOCAP_WEB_DIR when set. RuntimeFailure naming what is missing (three.js not installed: the
// install step's npm packages) when it is incomplete.
std::string InstalledPageDir();

}  // namespace mocap::view
