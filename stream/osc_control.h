#pragma once
// The stream's input side: a small OSC server (UDP) that takes a few commands (stream/README.md):
//
//   /mocap/v1/ping [i token]        -> /mocap/v1/pong [i token], back to the sender
//   /mocap/v1/record i on           -> kRecord (0 stop, 1 start)
//   /mocap/v1/subscribe s host i port    -> kSubscribe: stream to host:port too
//   /mocap/v1/unsubscribe s host i port  -> kUnsubscribe
//
// Poll-driven: the live loop owns the thread and calls Poll between frames; the server has no
// thread, lock or callback, and hands back what to do as values. Pings are answered inside
// Poll (they need the sender's address, and nothing else).
//
// Hostile input: anything from the network may be garbage. Every datagram is read whole
// (bounded buffer), parsed by liblo's validating deserialiser, and either accepted or counted
// as rejected with a reason ("not OSC", "too big", "unknown address", "wrong types", "bad port",
// ...), each datagram at least once; nothing from a packet can crash it, allocate without
// bound, or make Poll wait longer than its timeout. Bundles are unpacked (nested at most 4 deep)
// and acted on at once: control ignores timetags, so no packet can park work in a queue.
//
// Why not liblo's lo_server: in liblo 0.31 it binds every interface (an address to bind came in
// 0.32) and keeps bundles timetagged in the future in an unbounded queue; this server binds the
// address asked for, loopback by default, and keeps no queue.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace mocap::stream {

struct OscControlOptions {
  std::string host = "127.0.0.1";  // address to listen on: loopback, only this machine
  int port = 39570;                // 0: any free port (port() tells which); off VMC's 39539-39540
  int max_subscribers = 8;         // subscribe beyond: rejected ("too many subscribers")
  // A subscribe may name only the sender's own host unless this is set: otherwise one packet
  // with a forged source address could point the stream at a third machine.
  bool allow_foreign_subscribe = false;
  int max_datagrams_per_poll = 256;  // a flood cannot hold Poll longer than this many reads

  std::string Validate() const;  // empty when valid; else names the option
};

// A command for the live loop to carry out.
struct ControlCommand {
  enum class Kind { kRecord, kSubscribe, kUnsubscribe };
  Kind kind = Kind::kRecord;
  bool record = false;  // kRecord: start (true) or stop
  std::string host;     // kSubscribe, kUnsubscribe: numeric address
  int port = 0;
};

// What the server has seen since it started.
struct ControlStats {
  int64_t accepted = 0;      // messages acted on (ping, record, subscribe, ...)
  int64_t rejected = 0;      // datagrams or messages refused
  int64_t pongs_failed = 0;  // replies that could not be sent
  std::map<std::string, int64_t> rejected_by_reason;
  std::string
      last_rejection;  // reason and detail of the latest, e.g. "bad port: subscribe port 70000"
};

class OscControl {
 public:
  // InputError naming the option when it is bad; RuntimeFailure when the port cannot be bound
  // (in use, or not allowed).
  explicit OscControl(const OscControlOptions& options = {});
  ~OscControl();
  OscControl(const OscControl&) = delete;
  OscControl& operator=(const OscControl&) = delete;

  // Waits up to timeout_ms (0: not at all; negative is taken as 0) for a datagram, then handles
  // those waiting, at most max_datagrams_per_poll. Returns the commands they carried, in order.
  std::vector<ControlCommand> Poll(int timeout_ms);

  int port() const;  // the bound port
  const ControlStats& stats() const;
  // Subscribers accepted so far and not unsubscribed, "host:port".
  std::vector<std::string> subscribers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mocap::stream
