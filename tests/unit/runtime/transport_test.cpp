#include "hac/runtime/transport.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "hac/runtime/actor_system.hpp"

namespace hac {
namespace {

using namespace std::chrono_literals;

struct Add {
  static constexpr std::string_view hac_type_name = "test.Add";
  int n;
};
struct Get {
  static constexpr std::string_view hac_type_name = "test.Get";
};
struct Text {  // not trivially copyable, no Codec: local only
  std::string s;
};

struct Counter {
  using Handles = hac::Handles<Add, Get, Text>;
  int value = 0;
  void on(const Add& a) { value += a.n; }
  int on(const Get&) { return value; }
  void on(const Text&) {}
};

// An actor on node 1 asks an actor on node 2; the request and the reply cross as bytes.
struct RemoteAsker {
  using Handles = hac::Handles<>;
  ActorRef remote;
  std::promise<int>* out;
  void on_start(Context& ctx) {
    ctx.send(remote, Add{40});
    ctx.send(remote, Add{2});
    ctx.request(remote, Get{}).then([this](Context& c, int& v) {
      out->set_value(v);
      c.stop();
    });
  }
};

TEST(LoopbackTransport, SendAndRequestAcrossNodes) {
  ActorSystem a(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 1});
  ActorSystem b(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 2});
  LoopbackNetwork net;
  net.join(a);
  net.join(b);
  auto counter = b.spawn<Counter>();
  EXPECT_EQ(counter.node(), 2);
  std::promise<int> p;
  auto f = p.get_future();
  a.spawn<RemoteAsker>(counter, &p);
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(f.get(), 42);
  EXPECT_GE(net.carried(), 4u);  // two adds, one request, one reply
  EXPECT_EQ(a.stats().envelopes_out, 3u);
  EXPECT_EQ(b.stats().envelopes_in, 3u);
}

TEST(LoopbackTransport, UnserialisableTypeIsADeadLetterNotUB) {
  ActorSystem a(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 1});
  ActorSystem b(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 2});
  LoopbackNetwork net;
  net.join(a);
  net.join(b);
  auto counter = b.spawn<Counter>();
  a.send(counter, Text{"hello"});
  EXPECT_EQ(a.stats().dead_letters, 1u);
  EXPECT_EQ(b.stats().envelopes_in, 0u);
}

TEST(LoopbackTransport, NoRouteIsADeadLetter) {
  ActorSystem a(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 1});
  a.send(ActorRef(7, 1, 1), Add{1});
  EXPECT_EQ(a.stats().dead_letters, 1u);
}

std::vector<std::byte> envelope_for(ActorRef to, int n) {
  EnvelopeHeader h;
  h.type_id = type_id_v<Add>;
  h.payload_size = sizeof(Add);
  h.to = to.bits();
  std::vector<std::byte> buf(sizeof h + sizeof(Add));
  std::memcpy(buf.data(), &h, sizeof h);
  const Add a{n};
  std::memcpy(buf.data() + sizeof h, &a, sizeof a);
  return buf;
}

// Every field of an envelope from outside is validated; bad ones are rejected and counted.
TEST(Envelope, MalformedEnvelopesAreRejectedAndCounted) {
  ActorSystem b(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 2});
  auto counter = b.spawn<Counter>();
  ASSERT_TRUE(b.deliver_envelope(envelope_for(counter, 5)).has_value());

  auto mutate = [&](auto f) {
    auto buf = envelope_for(counter, 1);
    f(buf);
    return b.deliver_envelope(buf);
  };
  auto header = [](std::vector<std::byte>& buf) { return reinterpret_cast<EnvelopeHeader*>(buf.data()); };
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->magic = 1; }));
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->version = 9; }));
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->kind = 77; }));
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->payload_size = 3; }));
  EXPECT_FALSE(mutate([&](auto& buf) { buf.pop_back(); }));
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->to = ActorRef(3, 1, 1).bits(); }));
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->to = ActorRef(2, 0x3FFFFFFF, 1).bits(); }));
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->type_id = 0xDEADBEEF; }));
  EXPECT_FALSE(mutate([&](auto& buf) { header(buf)->type_id = type_id_v<detail::InitMsg>; }));
  EXPECT_FALSE(b.deliver_envelope(std::vector<std::byte>(10)));
  EXPECT_EQ(b.stats().envelopes_rejected, 10u);
  auto r = b.request<int>(counter, Get{}, 5s);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(*r, 5);  // only the good envelope had an effect
}

}  // namespace
}  // namespace hac
