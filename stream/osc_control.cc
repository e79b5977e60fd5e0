#include "stream/osc_control.h"

#include <arpa/inet.h>
#include <lo/lo.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "core/error.h"
#include "stream/osc_stream.h"

namespace mocap::stream {
namespace {

// Commands are tens of bytes; a datagram larger than this is not one (it is read and dropped
// whole: MSG_TRUNC tells its real size).
constexpr size_t kMaxCommandBytes = 4096;
constexpr int kMaxBundleDepth = 4;
// Text from a packet quoted in a rejection is cut to this, so a huge string stays out of logs.
constexpr size_t kMaxQuoted = 48;

// Packet text safe to print: printable ASCII, at most kMaxQuoted characters.
std::string Quoted(const char* text, size_t max_length = kMaxQuoted) {
  std::string out = "'";
  size_t n = 0;
  for (; text[n] != '\0' && n < max_length; ++n) {
    const unsigned char c = static_cast<unsigned char>(text[n]);
    out += c >= 0x20 && c < 0x7f ? static_cast<char>(c) : '?';
  }
  if (text[n] != '\0') out += "...";
  return out + "'";
}

std::string LibloError(int code) {
  switch (code) {
    case LO_EINVALIDPATH:
      return "invalid address string";
    case LO_ENOTYPE:
      return "no type tag string";
    case LO_EINVALIDTYPE:
      return "invalid type tag string";
    case LO_EBADTYPE:
      return "unknown type tag";
    case LO_ESIZE:
      return "bad size";
    case LO_EINVALIDARG:
      return "argument does not fit the packet";
    case LO_ETERM:
      return "string not terminated";
    case LO_EPAD:
      return "bad padding";
    default:
      return "liblo error " + std::to_string(code);
  }
}

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

}  // namespace

// An address without its port, IPv4-mapped IPv6 taken as IPv4 (a dual-stack socket reports
// IPv4 senders so). Outside the anonymous namespace: OscControl::Impl, a named type, holds one.
namespace osc_internal {
struct HostAddress {
  int family = AF_UNSPEC;
  unsigned char bytes[16] = {};
  bool operator==(const HostAddress& o) const {
    return family == o.family && std::memcmp(bytes, o.bytes, family == AF_INET ? 4 : 16) == 0;
  }
  std::string Text() const {
    char text[INET6_ADDRSTRLEN] = "";
    inet_ntop(family, bytes, text, sizeof text);
    return text;
  }
};
}  // namespace osc_internal

namespace {
using osc_internal::HostAddress;

bool ParseHost(const std::string& host, HostAddress* out) {
  const std::string numeric = host == "localhost" ? "127.0.0.1" : host;
  *out = HostAddress();
  if (inet_pton(AF_INET, numeric.c_str(), out->bytes) == 1) {
    out->family = AF_INET;
  } else if (inet_pton(AF_INET6, numeric.c_str(), out->bytes) == 1) {
    out->family = AF_INET6;
    static const unsigned char kMapped[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff};
    if (std::memcmp(out->bytes, kMapped, 12) == 0) {
      std::memmove(out->bytes, out->bytes + 12, 4);
      std::memset(out->bytes + 4, 0, 12);
      out->family = AF_INET;
    }
  } else {
    return false;
  }
  return true;
}

HostAddress HostOf(const sockaddr_storage& a) {
  char text[INET6_ADDRSTRLEN] = "";
  if (a.ss_family == AF_INET) {
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in&>(a).sin_addr, text, sizeof text);
  } else if (a.ss_family == AF_INET6) {
    inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6&>(a).sin6_addr, text, sizeof text);
  }
  HostAddress h;
  ParseHost(text, &h);
  return h;
}

// An argument's value. liblo's lo_arg is a union with 8-byte members, but arguments sit at
// 4-byte offsets in the packet: reading through the union would be a misaligned access.
int32_t Int32Arg(const lo_arg* arg) {
  int32_t v = 0;
  std::memcpy(&v, arg, sizeof v);
  return v;
}
const char* StringArg(const lo_arg* arg) { return reinterpret_cast<const char*>(arg); }

// liblo's message, freed on every path out.
class Message {
 public:
  explicit Message(lo_message m) : m_(m) {}
  ~Message() {
    if (m_ != nullptr) lo_message_free(m_);
  }
  Message(const Message&) = delete;
  Message& operator=(const Message&) = delete;
  lo_message get() const { return m_; }

 private:
  lo_message m_;
};

}  // namespace

std::string OscControlOptions::Validate() const {
  if (!IsStreamHost(host)) {
    return "OscControlOptions.host: '" + host +
           "' is not a numeric IPv4 or IPv6 address or localhost";
  }
  if (port < 0 || port > 65535)
    return "OscControlOptions.port: must be 0..65535, got " + std::to_string(port);
  if (max_subscribers < 0)
    return "OscControlOptions.max_subscribers: must be >= 0, got " +
           std::to_string(max_subscribers);
  if (max_datagrams_per_poll < 1) {
    return "OscControlOptions.max_datagrams_per_poll: must be >= 1, got " +
           std::to_string(max_datagrams_per_poll);
  }
  return "";
}

struct OscControl::Impl {
  struct Subscriber {
    osc_internal::HostAddress host;
    int port = 0;
  };

  OscControlOptions options;
  int socket = -1;
  int port = 0;
  ControlStats stats;
  std::vector<Subscriber> subscribers;
  std::vector<unsigned char> buffer = std::vector<unsigned char>(kMaxCommandBytes);
  std::vector<char> reply;
  // The datagram being handled: who sent it, and where its commands go.
  sockaddr_storage sender{};
  socklen_t sender_length = 0;
  std::vector<ControlCommand>* commands = nullptr;

  ~Impl() {
    if (socket >= 0) close(socket);
  }

  void Reject(const std::string& reason, const std::string& detail) {
    ++stats.rejected;
    ++stats.rejected_by_reason[reason];
    stats.last_rejection = detail.empty() ? reason : reason + ": " + detail;
  }

  void HandleDatagram(size_t size) {
    const unsigned char* data = buffer.data();
    if (size == 0) return Reject("empty", "");
    if (size > buffer.size())
      return Reject("too big", std::to_string(size) + " bytes, commands are under " +
                                   std::to_string(buffer.size()));
    if (size >= 8 && std::memcmp(data, "#bundle", 8) == 0) return HandleBundle(data, size, 0);
    HandleMessage(data, size);
  }

  // Elements one by one, each acted on at once whatever the timetag (see the header).
  void HandleBundle(const unsigned char* data, size_t size, int depth) {
    if (depth >= kMaxBundleDepth)
      return Reject("bad bundle", "nested deeper than " + std::to_string(kMaxBundleDepth));
    if (size < 16) return Reject("bad bundle", "shorter than its 16-byte header");
    // Counted like any other datagram, so that every datagram is counted at least once.
    if (size == 16) return Reject("bad bundle", "empty");
    size_t pos = 16;
    while (pos < size) {
      if (size - pos < 4) return Reject("bad bundle", "truncated element size");
      const uint32_t length = BigEndian32(data + pos);
      pos += 4;
      if (length == 0 || length % 4 != 0 || length > size - pos) {
        return Reject("bad bundle", "element of " + std::to_string(length) + " bytes in " +
                                        std::to_string(size - pos) + " left");
      }
      const unsigned char* element = data + pos;
      if (length >= 8 && std::memcmp(element, "#bundle", 8) == 0) {
        HandleBundle(element, length, depth + 1);
      } else {
        HandleMessage(element, length);
      }
      pos += length;
    }
  }

  void HandleMessage(const unsigned char* data, size_t size) {
    int result = 0;
    // liblo validates the address, the type tags and every argument against the size.
    Message message(lo_message_deserialise(const_cast<unsigned char*>(data), size, &result));
    if (message.get() == nullptr) return Reject("not OSC", LibloError(result));
    const char* address = reinterpret_cast<const char*>(data);  // validated: terminated in size
    const std::string types = lo_message_get_types(message.get());
    lo_arg** argv = lo_message_get_argv(message.get());
    const std::string path = address;
    if (path == "/mocap/v1/ping") return Ping(types, argv);
    if (path == "/mocap/v1/record") return Record(types, argv);
    if (path == "/mocap/v1/subscribe") return Subscription(types, argv, true);
    if (path == "/mocap/v1/unsubscribe") return Subscription(types, argv, false);
    Reject("unknown address", Quoted(address));
  }

  void WrongTypes(const std::string& what, const char* expected, const std::string& types) {
    Reject("wrong types", what + " takes " + expected + ", got " + Quoted(("," + types).c_str()));
  }

  void Ping(const std::string& types, lo_arg** argv) {
    if (types != "" && types != "i") return WrongTypes("ping", "',' or ',i'", types);
    ++stats.accepted;
    Message pong(lo_message_new());
    if (types == "i") lo_message_add_int32(pong.get(), Int32Arg(argv[0]));
    const char* path = "/mocap/v1/pong";
    reply.resize(lo_message_length(pong.get(), path));
    size_t size = 0;
    lo_message_serialise(pong.get(), path, reply.data(), &size);
    // Non-blocking: a sender that does not read its replies cannot stall the live loop.
    if (sendto(socket, reply.data(), size, MSG_DONTWAIT | MSG_NOSIGNAL,
               reinterpret_cast<const sockaddr*>(&sender), sender_length) < 0) {
      ++stats.pongs_failed;
    }
  }

  void Record(const std::string& types, lo_arg** argv) {
    if (types != "i") return WrongTypes("record", "',i'", types);
    const int32_t on = Int32Arg(argv[0]);
    if (on != 0 && on != 1)
      return Reject("bad value", "record takes 0 or 1, got " + std::to_string(on));
    ++stats.accepted;
    ControlCommand c;
    c.kind = ControlCommand::Kind::kRecord;
    c.record = on == 1;
    commands->push_back(c);
  }

  void Subscription(const std::string& types, lo_arg** argv, bool subscribe) {
    const std::string what = subscribe ? "subscribe" : "unsubscribe";
    if (types != "si") return WrongTypes(what, "',si'", types);
    const char* host_text = StringArg(argv[0]);
    const int32_t port_number = Int32Arg(argv[1]);
    if (port_number < 1 || port_number > 65535)
      return Reject("bad port", what + " port " + std::to_string(port_number));
    const HostAddress from = HostOf(sender);
    HostAddress host;
    if (host_text[0] == '\0') {
      host = from;  // empty: the sender itself, which need not know its own address
    } else if (!IsStreamHost(host_text) || !ParseHost(host_text, &host)) {
      return Reject("bad host", what + " host " + Quoted(host_text));
    }
    if (!options.allow_foreign_subscribe && !(host == from)) {
      return Reject("foreign host",
                    what + " names " + host.Text() + ", the sender is " + from.Text());
    }
    auto known = std::find_if(subscribers.begin(), subscribers.end(), [&](const Subscriber& s) {
      return s.host == host && s.port == port_number;
    });
    if (!subscribe && known == subscribers.end()) {
      return Reject("not subscribed", host.Text() + ":" + std::to_string(port_number));
    }
    if (subscribe && known == subscribers.end() &&
        static_cast<int>(subscribers.size()) >= options.max_subscribers) {
      return Reject("too many subscribers", "at most " + std::to_string(options.max_subscribers));
    }
    ++stats.accepted;
    if (subscribe && known != subscribers.end()) return;  // already streaming there
    if (subscribe) {
      subscribers.push_back({host, port_number});
    } else {
      subscribers.erase(known);
    }
    ControlCommand c;
    c.kind = subscribe ? ControlCommand::Kind::kSubscribe : ControlCommand::Kind::kUnsubscribe;
    c.host = host.Text();
    c.port = port_number;
    commands->push_back(c);
  }
};

OscControl::OscControl(const OscControlOptions& options) : impl_(std::make_unique<Impl>()) {
  if (const std::string problem = options.Validate(); !problem.empty()) throw InputError(problem);
  impl_->options = options;
  HostAddress host;
  MOCAP_CHECK(ParseHost(options.host, &host));
  sockaddr_storage address{};
  socklen_t length = 0;
  if (host.family == AF_INET) {
    auto& a = reinterpret_cast<sockaddr_in&>(address);
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(options.port));
    std::memcpy(&a.sin_addr, host.bytes, 4);
    length = sizeof a;
  } else {
    auto& a = reinterpret_cast<sockaddr_in6&>(address);
    a.sin6_family = AF_INET6;
    a.sin6_port = htons(static_cast<uint16_t>(options.port));
    std::memcpy(&a.sin6_addr, host.bytes, 16);
    length = sizeof a;
  }
  const std::string where = options.host + ":" + std::to_string(options.port);
  impl_->socket = socket(host.family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (impl_->socket < 0)
    throw RuntimeFailure("OSC control: cannot open a UDP socket: " +
                         std::string(std::strerror(errno)));
  if (bind(impl_->socket, reinterpret_cast<const sockaddr*>(&address), length) != 0) {
    throw RuntimeFailure("OSC control: cannot listen on " + where +
                         " (OscControlOptions.host, .port): " + std::strerror(errno));
  }
  sockaddr_storage bound{};
  socklen_t bound_length = sizeof bound;
  MOCAP_CHECK(getsockname(impl_->socket, reinterpret_cast<sockaddr*>(&bound), &bound_length) == 0);
  impl_->port = ntohs(host.family == AF_INET ? reinterpret_cast<sockaddr_in&>(bound).sin_port
                                             : reinterpret_cast<sockaddr_in6&>(bound).sin6_port);
}

OscControl::~OscControl() = default;

std::vector<ControlCommand> OscControl::Poll(int timeout_ms) {
  Impl& m = *impl_;
  std::vector<ControlCommand> commands;
  m.commands = &commands;
  pollfd ready{m.socket, POLLIN, 0};
  if (poll(&ready, 1, std::max(0, timeout_ms)) <= 0) return commands;
  for (int n = 0; n < m.options.max_datagrams_per_poll; ++n) {
    m.sender_length = sizeof m.sender;
    // MSG_TRUNC: the datagram's real length even when it did not fit the buffer.
    const ssize_t size =
        recvfrom(m.socket, m.buffer.data(), m.buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                 reinterpret_cast<sockaddr*>(&m.sender), &m.sender_length);
    if (size < 0) {
      if (errno == EINTR) continue;
      break;  // nothing more waiting (EAGAIN), or an error a retry would repeat
    }
    m.HandleDatagram(static_cast<size_t>(size));
  }
  m.commands = nullptr;
  return commands;
}

int OscControl::port() const { return impl_->port; }
const ControlStats& OscControl::stats() const { return impl_->stats; }

std::vector<std::string> OscControl::subscribers() const {
  std::vector<std::string> out;
  for (const Impl::Subscriber& s : impl_->subscribers)
    out.push_back(s.host.Text() + ":" + std::to_string(s.port));
  return out;
}

}  // namespace mocap::stream
