#include "view/web_server.h"

#include <civetweb.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "core/error.h"

namespace mocap::view {

namespace fs = std::filesystem;

struct WebServer::Impl {
  WebServerOptions options;
  ApiHandler api;
  MessageHandler on_message;
  mg_context* context = nullptr;
  int port = 0;
  mutable std::mutex clients_mutex;  // also held while writing to them: a client closing waits
  std::vector<mg_connection*> clients;
  // Clients' messages, answered on a thread of our own: civetweb's workers run on 100 KB stacks,
  // which a handler's parsing and printing must not have to fit in.
  std::mutex inbox_mutex;
  std::condition_variable inbox_ready;
  std::deque<std::pair<const mg_connection*, std::string>> inbox;
  bool stopping = false;
  std::thread answering;

  void Answer();
};

// Keeps at most this many messages waiting; a client flooding past it loses the rest.
constexpr size_t kInboxLimit = 256;

void WebServer::Impl::Answer() {
  std::unique_lock<std::mutex> lock(inbox_mutex);
  while (true) {
    inbox_ready.wait(lock, [this] { return stopping || !inbox.empty(); });
    if (stopping) return;
    auto [conn, text] = std::move(inbox.front());
    inbox.pop_front();
    lock.unlock();
    const std::string reply = on_message(text);
    if (!reply.empty()) {
      std::lock_guard<std::mutex> hold(clients_mutex);
      // Only to a client still connected (its connection is gone once it closed).
      const auto it = std::find(clients.begin(), clients.end(), conn);
      if (it != clients.end())
        mg_websocket_write(*it, MG_WEBSOCKET_OPCODE_TEXT, reply.data(), reply.size());
    }
    lock.lock();
  }
}

namespace {

const char* ContentType(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".png") return "image/png";
  if (ext == ".json") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

// A path of the page's own folder: letters, digits and . _ - / only, no "..".
bool SafePath(const std::string& path) {
  if (path.empty() || path[0] != '/' || path.find("..") != std::string::npos) return false;
  return std::all_of(path.begin(), path.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ||
           c == '/';
  });
}

void Send(mg_connection* conn, const HttpReply& reply) {
  const char* reason = reply.status == 200   ? "OK"
                       : reply.status == 404 ? "Not Found"
                       : reply.status == 400 ? "Bad Request"
                                             : "Error";
  mg_printf(
      conn,
      "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\nCache-Control: no-store\r\n"
      "Connection: close\r\n\r\n",
      reply.status, reason, reply.content_type.c_str(), reply.body.size());
  mg_write(conn, reply.body.data(), reply.body.size());
}

std::optional<HttpReply> PageFile(const std::string& page_dir, std::string path) {
  if (path == "/") path = "/index.html";
  if (!SafePath(path)) return std::nullopt;
  std::ifstream in(page_dir + path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream body;
  body << in.rdbuf();
  return HttpReply{200, ContentType(path), body.str()};
}

int OnRequest(mg_connection* conn, void* data) {
  auto* impl = static_cast<WebServer::Impl*>(data);
  const mg_request_info* info = mg_get_request_info(conn);
  HttpRequest request{info->local_uri ? info->local_uri : "/",
                      info->query_string ? info->query_string : ""};
  std::optional<HttpReply> reply;
  try {
    reply = request.path.rfind("/api/", 0) == 0 ? impl->api(request)
                                                : PageFile(impl->options.page_dir, request.path);
  } catch (const InputError& e) {
    reply = HttpReply{400, "text/plain; charset=utf-8", std::string(e.what()) + "\n"};
  } catch (const std::exception& e) {
    reply = HttpReply{500, "text/plain; charset=utf-8", std::string(e.what()) + "\n"};
  }
  if (!reply) reply = HttpReply{404, "text/plain; charset=utf-8", request.path + ": not here\n"};
  Send(conn, *reply);
  return reply->status;
}

int OnWebSocketConnect(const mg_connection*, void*) { return 0; }  // 0: accept

void OnWebSocketReady(mg_connection* conn, void* data) {
  auto* impl = static_cast<WebServer::Impl*>(data);
  std::lock_guard<std::mutex> lock(impl->clients_mutex);
  impl->clients.push_back(conn);
}

int OnWebSocketData(mg_connection* conn, int flags, char* bytes, size_t size, void* data) {
  auto* impl = static_cast<WebServer::Impl*>(data);
  const int opcode = flags & 0xf;
  if (opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
  if (opcode != MG_WEBSOCKET_OPCODE_TEXT && opcode != MG_WEBSOCKET_OPCODE_BINARY)
    return 1;  // ping, pong, continuation
  if (!impl->on_message) return 1;
  {
    std::lock_guard<std::mutex> lock(impl->inbox_mutex);
    if (impl->inbox.size() < kInboxLimit) impl->inbox.emplace_back(conn, std::string(bytes, size));
  }
  impl->inbox_ready.notify_one();
  return 1;
}

void OnWebSocketClose(const mg_connection* conn, void* data) {
  auto* impl = static_cast<WebServer::Impl*>(data);
  std::lock_guard<std::mutex> lock(impl->clients_mutex);
  impl->clients.erase(std::remove(impl->clients.begin(), impl->clients.end(), conn),
                      impl->clients.end());
}

// Why host:port cannot be listened on, as the system says it (civetweb's own message does not
// say): a plain socket bound there and let go.
std::string BindProblem(const std::string& host, int port) {
  addrinfo hints{}, *found = nullptr;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  if (const int e = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
      e != 0) {
    return std::string("not an address: ") + gai_strerror(e);
  }
  std::string problem;
  const int fd = socket(found->ai_family, found->ai_socktype, found->ai_protocol);
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);  // as civetweb binds
  if (fd < 0 || bind(fd, found->ai_addr, found->ai_addrlen) != 0 || listen(fd, 1) != 0)
    problem = std::strerror(errno);
  if (fd >= 0) close(fd);
  freeaddrinfo(found);
  return problem;
}

}  // namespace

WebServer::WebServer(const WebServerOptions& options, ApiHandler api, MessageHandler on_message)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->api = std::move(api);
  impl_->on_message = std::move(on_message);
  if (!fs::exists(options.page_dir + "/index.html"))
    throw InputError(options.page_dir + ": the viewer's page (index.html) is not there");
  if (options.port < 0 || options.port > 65535)
    throw InputError("--port " + std::to_string(options.port) + ": not a port number (0-65535)");
  static const unsigned features = mg_init_library(MG_FEATURES_WEBSOCKET);
  if (!(features & MG_FEATURES_WEBSOCKET) && !mg_check_feature(MG_FEATURES_WEBSOCKET)) {
    throw RuntimeFailure("civetweb was built without WebSocket support");
  }
  // IPv6 literals go in brackets in civetweb's listening_ports.
  const std::string host =
      options.host.find(':') != std::string::npos ? "[" + options.host + "]" : options.host;
  const std::string listen = host + ":" + std::to_string(options.port);
  // Each WebSocket client holds a worker thread while it is connected; a few more serve files.
  // Clients are pinged every 30 s and dropped when they do not answer (a page answers by
  // itself, however idle); a longer timeout (an hour) made mg_stop take 2 s.
  const char* config[] = {"listening_ports",
                          listen.c_str(),
                          "num_threads",
                          "16",
                          "enable_websocket_ping_pong",
                          "yes",
                          "websocket_timeout_ms",
                          "30000",
                          nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = [](const mg_connection*, const char*) {
    return 1;
  };  // errors come back below
  mg_init_data init{&callbacks, impl_.get(), config};
  char text[256] = {};
  unsigned code = 0;
  mg_error_data error{&code, text, sizeof text};
  impl_->context = mg_start2(&init, &error);
  if (!impl_->context) {
    const std::string why = BindProblem(options.host, options.port);
    throw InputError(
        "--port " + std::to_string(options.port) + ": cannot listen on " + options.host + ":" +
        std::to_string(options.port) + " (" + (why.empty() ? "" : why + "; ") +
        "civetweb: " + (text[0] ? std::string(text) : "error " + std::to_string(code)) + ")");
  }
  mg_server_port ports[4] = {};
  const int n = mg_get_server_ports(impl_->context, 4, ports);
  impl_->port = n > 0 ? ports[0].port : options.port;
  if (impl_->on_message) impl_->answering = std::thread([impl = impl_.get()] { impl->Answer(); });
  mg_set_request_handler(impl_->context, "/", OnRequest, impl_.get());
  mg_set_websocket_handler(impl_->context, "/ws", OnWebSocketConnect, OnWebSocketReady,
                           OnWebSocketData, OnWebSocketClose, impl_.get());
}

namespace {

// civetweb's listening thread polls with a 2 s timeout and looks at its stop flag in between:
// a connection made just after mg_stop has set the flag wakes it (a Ctrl-C then stops the
// viewer at once, not 2 s later).
void WakeListener(const std::string& host, int port) {
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  addrinfo hints{}, *found = nullptr;
  hints.ai_socktype = SOCK_STREAM;
  const std::string to = host == "0.0.0.0" ? "127.0.0.1" : host == "::" ? "::1" : host;
  if (getaddrinfo(to.c_str(), std::to_string(port).c_str(), &hints, &found) != 0) return;
  const int fd = socket(found->ai_family, found->ai_socktype, found->ai_protocol);
  if (fd >= 0) {
    (void)connect(fd, found->ai_addr, found->ai_addrlen);
    close(fd);
  }
  freeaddrinfo(found);
}

}  // namespace

WebServer::~WebServer() {
  if (impl_->context) {
    std::thread waker(WakeListener, impl_->options.host, impl_->port);
    mg_stop(impl_->context);  // no client left, no message coming
    waker.join();
  }
  {
    std::lock_guard<std::mutex> lock(impl_->inbox_mutex);
    impl_->stopping = true;
  }
  impl_->inbox_ready.notify_one();
  if (impl_->answering.joinable()) impl_->answering.join();
}

int WebServer::port() const { return impl_->port; }

std::string WebServer::url() const {
  const std::string& h = impl_->options.host;
  const std::string host = h.find(':') != std::string::npos ? "[" + h + "]" : h;
  return "http://" + host + ":" + std::to_string(impl_->port) + "/";
}

int WebServer::Broadcast(const std::string& text) {
  std::lock_guard<std::mutex> lock(impl_->clients_mutex);
  int sent = 0;
  for (mg_connection* c : impl_->clients)
    sent += mg_websocket_write(c, MG_WEBSOCKET_OPCODE_TEXT, text.data(), text.size()) > 0;
  return sent;
}

int WebServer::clients() const {
  std::lock_guard<std::mutex> lock(impl_->clients_mutex);
  return static_cast<int>(impl_->clients.size());
}

std::string InstalledPageDir() {
  std::string dir;
  if (const char* env = std::getenv("MOCAP_WEB_DIR"); env && *env) {
    dir = env;
  } else {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec)
      throw RuntimeFailure("cannot find the running program (/proc/self/exe): " + ec.message());
    dir = (exe.parent_path() / "web").string();
  }
  if (!fs::exists(dir + "/index.html"))
    throw RuntimeFailure(dir + ": the viewer's page is not installed there (build mocap again)");
  if (!fs::exists(dir + "/three/three.module.js")) {
    throw RuntimeFailure(dir +
                         "/three: three.js is not installed (scripts/install-deps.sh installs it "
                         "with npm, then build again)");
  }
  return dir;
}

}  // namespace mocap::view
