#include "stream/osc_control.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <lo/lo.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "ik/figure.h"
#include "stream/osc_stream.h"
#include "stream/udp_test_support.h"

namespace mocap::stream {
namespace {

using Bytes = std::vector<unsigned char>;
using Clock = std::chrono::steady_clock;

// An OSC message's bytes, built and serialised by liblo: `types` says which of the values to use.
Bytes Osc(const char* address, const std::string& types,
          const std::vector<std::string>& strings = {}, const std::vector<int>& ints = {}) {
  lo_message m = lo_message_new();
  size_t s = 0, i = 0;
  for (const char t : types) {
    if (t == 's') lo_message_add_string(m, strings[s++].c_str());
    if (t == 'i') lo_message_add_int32(m, ints[i++]);
    if (t == 'f') lo_message_add_float(m, 1.0f);
  }
  Bytes out(lo_message_length(m, address));
  size_t size = 0;
  lo_message_serialise(m, address, out.data(), &size);
  lo_message_free(m);
  return out;
}

void AppendBigEndian(uint32_t v, Bytes* out) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out->push_back(static_cast<unsigned char>(v >> shift));
}

// A bundle of `elements` with timetag sec.frac (NTP).
Bytes Bundle(const std::vector<Bytes>& elements, uint32_t sec = 0, uint32_t frac = 1) {
  Bytes out = {'#', 'b', 'u', 'n', 'd', 'l', 'e', 0};
  AppendBigEndian(sec, &out);
  AppendBigEndian(frac, &out);
  for (const Bytes& e : elements) {
    AppendBigEndian(static_cast<uint32_t>(e.size()), &out);
    out.insert(out.end(), e.begin(), e.end());
  }
  return out;
}

OscControlOptions AnyPort() {
  OscControlOptions o;
  o.port = 0;
  return o;
}

// Sends `data` and polls until the server has counted `n` more rejections (at most 2 s).
// Returns what they were counted as, by reason.
std::map<std::string, int64_t> ExpectRejected(OscControl* control, const LoopbackUdp& client,
                                              const Bytes& data, int n = 1) {
  const ControlStats before = control->stats();
  client.Send(control->port(), data);
  const auto end = Clock::now() + std::chrono::seconds(2);
  std::vector<ControlCommand> commands;
  while (control->stats().rejected < before.rejected + n && Clock::now() < end) {
    for (const ControlCommand& c : control->Poll(10)) commands.push_back(c);
  }
  EXPECT_EQ(control->stats().rejected, before.rejected + n)
      << "last: " << control->stats().last_rejection;
  EXPECT_EQ(control->stats().accepted, before.accepted);
  EXPECT_TRUE(commands.empty());
  std::map<std::string, int64_t> grew;
  for (const auto& [reason, count] : control->stats().rejected_by_reason) {
    const auto was = before.rejected_by_reason.find(reason);
    const int64_t delta = count - (was == before.rejected_by_reason.end() ? 0 : was->second);
    if (delta > 0) grew[reason] = delta;
  }
  return grew;
}

// Sends `data` and polls until the server has accepted one more message (at most 2 s).
std::vector<ControlCommand> ExpectAccepted(OscControl* control, const LoopbackUdp& client,
                                           const Bytes& data, int n = 1) {
  const ControlStats before = control->stats();
  client.Send(control->port(), data);
  const auto end = Clock::now() + std::chrono::seconds(2);
  std::vector<ControlCommand> commands;
  while (control->stats().accepted < before.accepted + n && Clock::now() < end) {
    for (const ControlCommand& c : control->Poll(10)) commands.push_back(c);
  }
  EXPECT_EQ(control->stats().accepted, before.accepted + n);
  EXPECT_EQ(control->stats().rejected, before.rejected) << control->stats().last_rejection;
  return commands;
}

TEST(OscControl, SurvivesHostilePacketsAndStillAnswersPing) {
  OscControl control(AnyPort());
  LoopbackUdp client;
  int64_t hostile = 0;
  const auto expect_reason = [&](const Bytes& data, const std::string& reason) {
    const auto grew = ExpectRejected(&control, client, data);
    EXPECT_EQ(grew, (std::map<std::string, int64_t>{{reason, 1}}))
        << control.stats().last_rejection;
    ++hostile;
  };

  // Random bytes, of every small length and some larger ones.
  std::mt19937 random(7);
  for (int n = 0; n < 150; ++n) {
    Bytes junk(1 + random() % (n < 60 ? 64 : 1400));
    for (unsigned char& b : junk) b = static_cast<unsigned char>(random());
    ExpectRejected(&control, client, junk);
    ++hostile;
  }
  expect_reason({}, "empty");
  // Truncated: every proper prefix of a valid subscribe and of a valid record.
  for (const Bytes& whole : {Osc("/mocap/v1/subscribe", "si", {"127.0.0.1"}, {9000}),
                             Osc("/mocap/v1/record", "i", {}, {1})}) {
    for (size_t n = 1; n < whole.size(); ++n) {
      ExpectRejected(&control, client, Bytes(whole.begin(), whole.begin() + n));
      ++hostile;
    }
  }
  // Valid addresses with the wrong type tags, or types liblo does not know.
  expect_reason(Osc("/mocap/v1/record", "s", {"yes"}), "wrong types");
  expect_reason(Osc("/mocap/v1/record", "f"), "wrong types");
  expect_reason(Osc("/mocap/v1/subscribe", "is", {"127.0.0.1"}, {9000}), "wrong types");
  expect_reason(Osc("/mocap/v1/ping", "ss", {"a", "b"}), "wrong types");
  Bytes unknown_type = Osc("/mocap/v1/record", "i", {}, {1});
  ASSERT_EQ(unknown_type[21], 'i');  // the type tags ",i" follow the 20-byte address
  unknown_type[21] = 'Z';
  expect_reason(unknown_type, "not OSC");
  // Values out of range, hosts that are not addresses, a third machine.
  expect_reason(Osc("/mocap/v1/record", "i", {}, {7}), "bad value");
  for (const int port : {0, -1, 70000})
    expect_reason(Osc("/mocap/v1/subscribe", "si", {"127.0.0.1"}, {port}), "bad port");
  expect_reason(Osc("/mocap/v1/subscribe", "si", {"not-an-address"}, {9000}), "bad host");
  expect_reason(Osc("/mocap/v1/subscribe", "si", {"10.1.2.3"}, {9000}), "foreign host");
  expect_reason(Osc("/mocap/v1/unsubscribe", "si", {"127.0.0.1"}, {9000}), "not subscribed");
  expect_reason(Osc("/mocap/v1/explode", ""), "unknown address");
  expect_reason(Osc("/mocap/v2/ping", ""), "unknown address");
  // Huge: a subscribe with a 64 KB host name (valid OSC), and 64 KB of garbage.
  expect_reason(Osc("/mocap/v1/subscribe", "si", {std::string(65000, 'x')}, {9000}), "too big");
  Bytes big(65000);
  for (unsigned char& b : big) b = static_cast<unsigned char>(random());
  expect_reason(big, "too big");
  // Bundles that lie about their sizes or nest without end.
  Bytes overrun = Bundle({Osc("/mocap/v1/ping", "")});
  overrun[19] = 200;  // the element claims 200 bytes
  expect_reason(overrun, "bad bundle");
  expect_reason(Bytes(overrun.begin(), overrun.begin() + 12), "bad bundle");
  Bytes nested = Osc("/mocap/v1/ping", "");
  for (int depth = 0; depth < 6; ++depth) nested = Bundle({nested});
  expect_reason(nested, "bad bundle");

  expect_reason(Bundle({}), "bad bundle");

  EXPECT_EQ(control.stats().rejected, hostile);
  EXPECT_EQ(control.stats().accepted, 0);
  EXPECT_LE(control.stats().last_rejection.size(), 200u) << "packet text is quoted short";

  // After all that, a ping is still answered, to the sender, with its token.
  client.Send(control.port(), Osc("/mocap/v1/ping", "i", {}, {42}));
  std::optional<Bytes> pong;
  const auto end = Clock::now() + std::chrono::seconds(2);
  while (!pong && Clock::now() < end) {
    control.Poll(10);
    pong = client.Receive(10);
  }
  ASSERT_TRUE(pong.has_value()) << "no pong within 2 s";
  int result = 0;
  lo_message m = lo_message_deserialise(pong->data(), pong->size(), &result);
  ASSERT_NE(m, nullptr);
  EXPECT_STREQ(reinterpret_cast<const char*>(pong->data()), "/mocap/v1/pong");
  EXPECT_STREQ(lo_message_get_types(m), "i");
  int32_t token = 0;
  std::memcpy(&token, lo_message_get_argv(m)[0], sizeof token);  // lo_arg may sit misaligned
  EXPECT_EQ(token, 42);
  lo_message_free(m);
  EXPECT_EQ(control.stats().accepted, 1);
  EXPECT_EQ(control.stats().rejected, hostile);
}

// Valid commands with a few bytes changed: whatever they turn into, each datagram is counted
// (accepted or rejected) and the server goes on answering.
TEST(OscControl, SurvivesMutatedCommands) {
  OscControl control(AnyPort());
  LoopbackUdp client;
  const std::vector<Bytes> valid = {
      Osc("/mocap/v1/subscribe", "si", {"127.0.0.1"}, {9000}),
      Osc("/mocap/v1/record", "i", {}, {1}), Osc("/mocap/v1/ping", "i", {}, {5}),
      Bundle({Osc("/mocap/v1/record", "i", {}, {0}), Bundle({Osc("/mocap/v1/ping", "")})})};
  std::mt19937 random(11);
  for (int n = 0; n < 400; ++n) {
    Bytes data = valid[n % valid.size()];
    for (int flips = 1 + random() % 3; flips > 0; --flips)
      data[random() % data.size()] = static_cast<unsigned char>(random());
    if (random() % 4 == 0) data.resize(random() % data.size());
    const int64_t before = control.stats().accepted + control.stats().rejected;
    client.Send(control.port(), data);
    const auto end = Clock::now() + std::chrono::seconds(2);
    while (control.stats().accepted + control.stats().rejected == before && Clock::now() < end)
      control.Poll(10);
    ASSERT_GT(control.stats().accepted + control.stats().rejected, before)
        << "datagram " << n << " not counted";
    while (client.Receive(0)) {
    }  // pongs of pings that survived
  }
  EXPECT_GT(control.stats().rejected, 300);
  client.Send(control.port(), Osc("/mocap/v1/ping", "i", {}, {43}));
  std::optional<Bytes> pong;
  const auto end = Clock::now() + std::chrono::seconds(2);
  while (!pong && Clock::now() < end) {
    control.Poll(10);
    pong = client.Receive(10);
  }
  ASSERT_TRUE(pong.has_value());
  EXPECT_STREQ(reinterpret_cast<const char*>(pong->data()), "/mocap/v1/pong");
}

TEST(OscControl, CommandsComeBackAsValues) {
  OscControlOptions options = AnyPort();
  options.max_subscribers = 2;
  OscControl control(options);
  LoopbackUdp client;

  auto c = ExpectAccepted(&control, client, Osc("/mocap/v1/record", "i", {}, {1}));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].kind, ControlCommand::Kind::kRecord);
  EXPECT_TRUE(c[0].record);
  c = ExpectAccepted(&control, client, Osc("/mocap/v1/record", "i", {}, {0}));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_FALSE(c[0].record);

  c = ExpectAccepted(&control, client, Osc("/mocap/v1/subscribe", "si", {"127.0.0.1"}, {9001}));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].kind, ControlCommand::Kind::kSubscribe);
  EXPECT_EQ(c[0].host, "127.0.0.1");
  EXPECT_EQ(c[0].port, 9001);
  // Again: nothing new to do. An empty host is the sender's; "localhost" is loopback.
  EXPECT_TRUE(
      ExpectAccepted(&control, client, Osc("/mocap/v1/subscribe", "si", {"localhost"}, {9001}))
          .empty());
  c = ExpectAccepted(&control, client, Osc("/mocap/v1/subscribe", "si", {""}, {9002}));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].host, "127.0.0.1");
  EXPECT_EQ(control.subscribers(), (std::vector<std::string>{"127.0.0.1:9001", "127.0.0.1:9002"}));
  EXPECT_EQ(
      ExpectRejected(&control, client, Osc("/mocap/v1/subscribe", "si", {"127.0.0.1"}, {9003})),
      (std::map<std::string, int64_t>{{"too many subscribers", 1}}));
  c = ExpectAccepted(&control, client, Osc("/mocap/v1/unsubscribe", "si", {"127.0.0.1"}, {9001}));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].kind, ControlCommand::Kind::kUnsubscribe);
  EXPECT_EQ(control.subscribers(), std::vector<std::string>{"127.0.0.1:9002"});

  // A bundle's commands are acted on at once, whatever its timetag (here years ahead).
  c = ExpectAccepted(&control, client,
                     Bundle({Osc("/mocap/v1/record", "i", {}, {1}),
                             Bundle({Osc("/mocap/v1/unsubscribe", "si", {""}, {9002})})},
                            0xf0000000u, 0),
                     2);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].kind, ControlCommand::Kind::kRecord);
  EXPECT_EQ(c[1].kind, ControlCommand::Kind::kUnsubscribe);
  EXPECT_TRUE(control.subscribers().empty());
}

TEST(OscControl, ForeignSubscribeOnlyWhenAllowed) {
  OscControlOptions options = AnyPort();
  options.allow_foreign_subscribe = true;
  OscControl control(options);
  LoopbackUdp client;
  const auto c =
      ExpectAccepted(&control, client, Osc("/mocap/v1/subscribe", "si", {"10.1.2.3"}, {9000}));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].host, "10.1.2.3");
}

TEST(OscControl, SubscribeThenTheStreamReachesTheSubscriber) {
  OscControl control(AnyPort());
  LoopbackUdp subscriber;
  MarkerSet none;
  none.name = "test";
  const ik::Figure figure = ik::Figure::Reference(none);
  OscStreamOptions options;
  options.port = 9;  // discard: the first destination is not the one under test
  OscStream stream(figure, options);
  for (const ControlCommand& c : ExpectAccepted(
           &control, subscriber, Osc("/mocap/v1/subscribe", "si", {""}, {subscriber.port()}))) {
    if (c.kind == ControlCommand::Kind::kSubscribe) stream.AddDestination(c.host, c.port);
  }
  EXPECT_EQ(stream.num_destinations(), 2);
  StreamFrame frame;
  frame.pose = figure.ZeroPose();
  stream.Send(frame);
  const auto bundle = subscriber.Receive(2000);
  ASSERT_TRUE(bundle.has_value());
  EXPECT_EQ(std::memcmp(bundle->data(), "#bundle", 8), 0);
}

TEST(OscControl, BadOptionsAndBusyPortsThrow) {
  const auto message_of = [](const OscControlOptions& o) -> std::string {
    try {
      OscControl control(o);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  OscControlOptions bad_host = AnyPort();
  bad_host.host = "0.0.0.0.0";
  EXPECT_NE(message_of(bad_host).find("OscControlOptions.host"), std::string::npos);
  OscControlOptions bad_port;
  bad_port.port = 70000;
  EXPECT_NE(message_of(bad_port).find("OscControlOptions.port"), std::string::npos);
  OscControlOptions bad_poll = AnyPort();
  bad_poll.max_datagrams_per_poll = 0;
  EXPECT_THROW(OscControl{bad_poll}, InputError);

  OscControl first(AnyPort());
  OscControlOptions same = AnyPort();
  same.port = first.port();
  EXPECT_THROW(OscControl{same}, RuntimeFailure);
  EXPECT_NE(message_of(same).find("OscControlOptions.host, .port"), std::string::npos);
}

TEST(OscControl, PollReturnsWhenNothingCame) {
  OscControl control(AnyPort());
  EXPECT_TRUE(control.Poll(0).empty());
  EXPECT_TRUE(control.Poll(-1).empty()) << "a negative timeout must not wait forever";
  EXPECT_TRUE(control.Poll(5).empty());
  EXPECT_EQ(control.stats().accepted + control.stats().rejected, 0);
}

}  // namespace
}  // namespace mocap::stream
