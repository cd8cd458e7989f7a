// Two ActorSystems in two OS processes over the shared-memory transport: this test program is
// node 1, transport_peer (spawned per test) is node 2. Needs a RouDi: the one scripts/roudi.sh
// started (CTest's hac_roudi fixture or scripts/test.sh), else the tests start one through
// RoudiGuard, and skip with the reason if even that is impossible.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <future>
#include <thread>

#include "hac/runtime/actor_system.hpp"
#include "hac/transport/batch_format.hpp"
#include "hac/transport/roudi_guard.hpp"
#include "hac/transport/shm_transport.hpp"
#include "iceoryx_posh/popo/untyped_publisher.hpp"
#include "peer_protocol.hpp"

namespace hac::transport::test {
namespace {

using namespace std::chrono_literals;

// ---------------------------------------------------------------------------------------
// RouDi for the whole program.

class RoudiEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    auto g = RoudiGuard::acquire();
    if (g) {
      guard_.emplace(std::move(*g));
    } else {
      error_ = g.error().message();
    }
  }
  void TearDown() override { guard_.reset(); }
  static const std::string& error() { return error_; }

 private:
  std::optional<RoudiGuard> guard_;
  static inline std::string error_;
};
[[maybe_unused]] auto* const roudi_env = ::testing::AddGlobalTestEnvironment(new RoudiEnvironment);

// ---------------------------------------------------------------------------------------
// Actors of this process.

/// Counts Seq items and checks that each sender's arrive in order.
struct Tally {
  std::atomic<std::uint64_t> received{0};
  std::atomic<std::uint64_t> out_of_order{0};
  std::uint64_t expected = 0;
  std::promise<void> done;
};
struct Checker {
  using Handles = hac::Handles<Seq>;
  Tally* tally;
  std::vector<std::uint64_t> next{};
  void on(const Seq& s) {
    if (s.sender >= next.size()) next.resize(s.sender + 1, 0);
    // relaxed: counters; the promise publishes the final values.
    if (s.n != next[s.sender]) tally->out_of_order.fetch_add(1, std::memory_order_relaxed);
    next[s.sender] = s.n + 1;
    if (tally->received.fetch_add(1, std::memory_order_relaxed) + 1 == tally->expected) tally->done.set_value();
  }
};

/// Answers the peer's Ping requests and receives its Report.
struct Responder {
  using Handles = hac::Handles<Ping, Report>;
  std::promise<std::uint64_t>* report;
  Pong on(const Ping& p) { return Pong{p.k + 1}; }
  void on(const Report& r) { report->set_value(r.value); }
};

// ---------------------------------------------------------------------------------------
// Fixture: node 1 here, node 2 in a child process.

class ShmTransportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!RoudiEnvironment::error().empty()) GTEST_SKIP() << "no RouDi available: " << RoudiEnvironment::error();
    static int counter = 0;
    fleet_ = std::to_string(::getpid());  // appends only: GCC 12 warns (-Wrestrict) about "x" + string
    fleet_.insert(0, 1, 't');
    fleet_ += '-';
    fleet_ += std::to_string(counter++);
    sys_ = std::make_unique<ActorSystem>(SystemConfig{.mode = ClockMode::wall, .workers = 2, .node = 1, .name = "test"});
    ShmOptions o = options();
    o.fleet = fleet_;
    auto shm = ShmTransport::open(*sys_, o);
    ASSERT_TRUE(shm) << shm.error().message();
    shm_.emplace(std::move(*shm));
    ASSERT_TRUE(shm_->connect(2));
    auto child = ChildProcess::spawn(TRANSPORT_PEER_BIN, {fleet_, "2", "1"});
    ASSERT_TRUE(child) << "cannot start " << TRANSPORT_PEER_BIN;
    peer_.emplace(std::move(*child));
    auto line = peer_->read_line(20s);
    ASSERT_TRUE(line) << "the peer process did not report READY";
    ASSERT_EQ(line->rfind("READY ", 0), 0u) << *line;
    service_ = ActorRef::from_bits(std::stoull(line->substr(6)));
    ASSERT_EQ(service_.node(), 2);
    auto up = shm_->wait_connected(10s);
    ASSERT_TRUE(up) << up.error().message();
  }

  virtual ShmOptions options() const { return {}; }

  /// The transport's counters once at least `received` envelopes are counted (at most 5 s).
  /// The receive thread counts a batch after it has delivered all of it, so an actor can
  /// already have handled the batch's last envelope, and the test gone on, before the count.
  ShmStats stats_once_received(std::uint64_t received) const {
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    ShmStats st = shm_->stats();
    while (st.envelopes_received < received && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(1ms);
      st = shm_->stats();
    }
    return st;
  }

  /// The peer's actor requests from ours, then reports the answer: node 2 -> 1 -> 2 -> 1.
  void expect_ask_back() {
    std::promise<std::uint64_t> report;
    auto answered = report.get_future();
    const ActorRef responder = sys_->spawn<Responder>(&report);
    sys_->send(service_, AskBack{responder});
    ASSERT_EQ(answered.wait_for(10s), std::future_status::ready);
    EXPECT_EQ(answered.get(), 8u);
  }

  void TearDown() override {
    // The peer first (it flushes to us while our inbox still drains), then this node:
    // transport before system.
    peer_.reset();
    shm_.reset();
    sys_.reset();
  }

  std::string fleet_;
  std::unique_ptr<ActorSystem> sys_;
  std::optional<ShmTransport> shm_;
  std::optional<ChildProcess> peer_;
  ActorRef service_;
};

TEST_F(ShmTransportTest, MessagesAndRequestsCrossBothWays) {
  sys_->send(service_, Add{40});
  sys_->send(service_, Add{2});
  auto sum = sys_->request<Sum>(service_, GetSum{}, 10s);
  ASSERT_TRUE(sum) << sum.error().what;
  EXPECT_EQ(sum->value, 42);

  expect_ask_back();

  const ShmStats st = stats_once_received(3);
  EXPECT_GE(st.envelopes_sent, 4u);      // two adds, a request, a reply
  EXPECT_GE(st.envelopes_received, 3u);  // a reply, a request, a report
  EXPECT_EQ(st.chunks_rejected, 0u);
  EXPECT_EQ(st.envelopes_dropped, 0u);
}

/// This node's workers take the inbox themselves before they sleep (ShmOptions::worker_spin).
class BusyWorkersShmTransportTest : public ShmTransportTest {
 protected:
  ShmOptions options() const override {
    ShmOptions o;
    o.worker_spin = std::chrono::microseconds(300);
    return o;
  }
};

TEST_F(BusyWorkersShmTransportTest, RequestsAndRepliesFlowAndNothingIsLostOrLeftBehind) {
  // Thousands of request/reply round trips: the replies are taken by spinning workers (or,
  // between bursts, by the receive thread, which now polls); every one arrives, in order
  // with the one-way messages before it.
  std::int64_t want = 0;
  for (int i = 0; i < 3000; ++i) {
    sys_->send(service_, Add{i});
    want += i;
    if (i % 3 == 0) {
      auto sum = sys_->request<Sum>(service_, GetSum{}, 10s);
      ASSERT_TRUE(sum) << i << ": " << sum.error().what;
      EXPECT_EQ(sum->value, want) << i;
    }
    if (i % 500 == 0) std::this_thread::sleep_for(2ms);  // the workers park; the receive thread takes over
  }
  expect_ask_back();
  const ShmStats st = stats_once_received(1001);
  EXPECT_EQ(st.chunks_rejected, 0u);
  EXPECT_EQ(st.envelopes_dropped, 0u);
  EXPECT_GE(st.envelopes_received, 1001u);
}

TEST_F(ShmTransportTest, LargeMessagesTravelInChunksOfTheirOwnInOrder) {
  // 200 KB: larger than a 64 KiB batch; near 1 MiB: the runtime's largest payload.
  for (std::size_t size : {std::size_t{200'000}, std::size_t{EnvelopeHeader::max_payload - 8}}) {
    Blob b;
    b.bytes.resize(size);
    std::int64_t want = 0;
    for (std::size_t i = 0; i < size; ++i) {
      b.bytes[i] = static_cast<std::uint8_t>(i * 7);
      want += b.bytes[i];
    }
    sys_->send(service_, Add{1});  // small, before: must not be overtaken
    auto sum = sys_->request<Sum>(service_, std::move(b), 20s);
    ASSERT_TRUE(sum) << sum.error().what;
    EXPECT_EQ(sum->value, want) << size;
  }
  auto total = sys_->request<Sum>(service_, GetSum{}, 10s);
  ASSERT_TRUE(total) << total.error().what;
  EXPECT_EQ(total->value, 2);
  EXPECT_EQ(shm_->stats().send_refused, 0u);
  EXPECT_EQ(shm_->stats().envelopes_dropped, 0u);
}

TEST_F(ShmTransportTest, MillionMessagesArriveInOrderPerSenderNoneLost) {
  constexpr std::uint64_t per_sender = 250'000;
  constexpr std::uint32_t senders = 4;
  Tally tally;
  tally.expected = per_sender * senders;
  auto done = tally.done.get_future();
  const ActorRef checker = sys_->spawn<Checker>(&tally);
  sys_->send(service_, StreamTo{checker, senders, 0, per_sender});

  // Meanwhile the other direction: 200,000 adds from a thread that is no worker.
  constexpr std::int64_t adds = 200'000;
  for (std::int64_t i = 0; i < adds; ++i) sys_->send(service_, Add{1});

  ASSERT_EQ(done.wait_for(120s), std::future_status::ready)
      << "received " << tally.received.load() << " of " << tally.expected;
  EXPECT_EQ(tally.received.load(), tally.expected);
  EXPECT_EQ(tally.out_of_order.load(), 0u);
  auto sum = sys_->request<Sum>(service_, GetSum{}, 30s);
  ASSERT_TRUE(sum) << sum.error().what;
  EXPECT_EQ(sum->value, adds);

  const ShmStats st = stats_once_received(tally.expected);
  EXPECT_EQ(st.chunks_rejected, 0u);
  EXPECT_EQ(st.sequence_gaps, 0u);
  EXPECT_EQ(st.envelopes_dropped, 0u);
  EXPECT_EQ(st.send_refused, 0u);
  EXPECT_GE(st.envelopes_received, tally.expected);
  EXPECT_LT(st.chunks_received, tally.expected / 50) << "batching should pack many envelopes per chunk";
  EXPECT_EQ(sys_->stats().dead_letters, 0u);
}

/// A chunk of `bytes`, published raw to node 1's inbox.
void publish_raw(iox::popo::UntypedPublisher& pub, std::span<const std::byte> bytes) {
  auto loaned = pub.loan(static_cast<std::uint32_t>(bytes.size()));
  ASSERT_FALSE(loaned.has_error());
  std::memcpy(loaned.value(), bytes.data(), bytes.size());
  pub.publish(loaned.value());
}

TEST_F(ShmTransportTest, MalformedChunksAreRejectedAndCountedWhileGoodTrafficFlows) {
  constexpr std::uint64_t good = 300'000;
  Tally tally;
  tally.expected = good;
  auto done = tally.done.get_future();
  const ActorRef checker = sys_->spawn<Checker>(&tally);
  sys_->send(service_, StreamTo{checker, 1, 0, good});

  const InboxName name = inbox_name(fleet_, 1);
  iox::popo::PublisherOptions po;
  po.subscriberTooSlowPolicy = iox::popo::ConsumerTooSlowPolicy::WAIT_FOR_CONSUMER;  // else no connection
  iox::popo::UntypedPublisher pub({iox::capro::IdString_t(iox::cxx::TruncateToCapacity, name.service.c_str()),
                                   iox::capro::IdString_t(iox::cxx::TruncateToCapacity, name.instance.c_str()),
                                   iox::capro::IdString_t(iox::cxx::TruncateToCapacity, name.event.c_str())},
                                  po);
  for (int i = 0; i < 500 && !pub.hasSubscribers(); ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(pub.hasSubscribers());

  // A well-formed chunk from a made-up node 9 holding one envelope for the checker...
  EnvelopeHeader eh;
  eh.type_id = type_id_v<Seq>;
  eh.payload_size = sizeof(Seq);
  eh.to = checker.bits();
  std::vector<std::byte> env(sizeof eh + sizeof(Seq));
  std::memcpy(env.data(), &eh, sizeof eh);
  const Seq extra{7, 0, 0};  // sender 7: counted, but not part of the ordered stream
  std::memcpy(env.data() + sizeof eh, &extra, sizeof extra);
  BatchWriter w(4096);
  auto make = [&](auto mutate) {
    w.clear();
    w.append(env);
    auto bytes = w.finish(9, 1, 0);
    std::vector<std::byte> v(bytes.begin(), bytes.end());
    mutate(v);
    return v;
  };
  auto set_header = [](std::vector<std::byte>& v, auto edit) {
    BatchHeader h;
    std::memcpy(&h, v.data(), sizeof h);
    edit(h);
    std::memcpy(v.data(), &h, sizeof h);
  };
  std::vector<std::vector<std::byte>> malformed;
  malformed.push_back(make([&](auto& v) { set_header(v, [](BatchHeader& h) { h.magic = 0xBAD; }); }));
  malformed.push_back(make([&](auto& v) { v.resize(8); }));  // shorter than a header
  malformed.push_back(make([&](auto& v) { set_header(v, [](BatchHeader& h) { h.count = 2; }); }));
  malformed.push_back(make([&](auto& v) { set_header(v, [](BatchHeader& h) { h.dest_node = 5; }); }));
  malformed.push_back(make([&](auto& v) { set_header(v, [&](BatchHeader& h) { h.bytes = static_cast<std::uint32_t>(v.size() + 64); }); }));
  malformed.push_back(make([&](auto& v) {  // a record length that runs past the end
    RecordPrefix p{100000, 0};
    std::memcpy(v.data() + sizeof(BatchHeader), &p, sizeof p);
  }));
  malformed.push_back(make([&](auto& v) {  // 4 stray bytes after the last record
    v.resize(v.size() + 4);
    set_header(v, [&](BatchHeader& h) { h.bytes = static_cast<std::uint32_t>(v.size()); });
  }));
  // ...and a well-framed chunk whose envelope is garbage: deliver_envelope rejects it.
  auto bad_envelope = make([&](auto& v) { v[sizeof(BatchHeader) + sizeof(RecordPrefix)] = std::byte{0}; });
  // ...and the good one itself, which must arrive.
  auto good_chunk = make([](auto&) {});

  const std::uint64_t rejected_before = shm_->stats().chunks_rejected;
  for (const auto& m : malformed) publish_raw(pub, m);
  publish_raw(pub, bad_envelope);
  publish_raw(pub, good_chunk);

  ASSERT_EQ(done.wait_for(60s), std::future_status::ready)
      << "received " << tally.received.load() << " of " << tally.expected;
  // The extra Seq (sender 7) may be the last of `expected`: wait for the stream's remainder.
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (tally.received.load() < good + 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  EXPECT_EQ(tally.received.load(), good + 1);
  EXPECT_EQ(tally.out_of_order.load(), 0u);
  const ShmStats st = shm_->stats();
  EXPECT_EQ(st.chunks_rejected - rejected_before, malformed.size());
  EXPECT_GE(st.envelopes_rejected, 1u);
  EXPECT_GE(sys_->stats().envelopes_rejected, 1u);
}

TEST_F(ShmTransportTest, KilledPeerNeitherCrashesNorHangsTheSurvivor) {
  // The peer streams to us while we flood it; it is killed while we still flood it. It is
  // not killed while it publishes: a process killed inside publish() can die holding its
  // publisher's lock in shared memory, and RouDi, cleaning up, then waits for that lock
  // forever (iceoryx 2.0 issue 1711: seen here in 1 of 10 kills of a streaming peer, after
  // which every later test that needs RouDi failed). So its stream ends first.
  Tally tally;
  tally.expected = 200'000;
  auto streamed = tally.done.get_future();
  const ActorRef checker = sys_->spawn<Checker>(&tally);
  sys_->send(service_, StreamTo{checker, 1, 0, tally.expected});
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> sent{0};
  // Floods the peer from a thread that is no worker; sends block while the peer's inbox is
  // full (lossless), so this thread shows whether the survivor hangs.
  std::thread flood([&] {
    // acquire/relaxed: a stop flag and a progress counter.
    while (!stop.load(std::memory_order_acquire)) {
      sys_->send(service_, Add{1});
      sent.fetch_add(1, std::memory_order_relaxed);
    }
  });
  if (streamed.wait_for(120s) != std::future_status::ready) {
    stop.store(true, std::memory_order_release);
    flood.join();
    FAIL() << "the peer's stream did not arrive: " << tally.received.load() << " of "
           << tally.expected;
  }
  EXPECT_EQ(tally.out_of_order.load(), 0u);
  // The last chunk is in our queue before the peer's publish() returns: give it time to.
  std::this_thread::sleep_for(200ms);
  // Stopped, the peer stops draining: its queue fills and our publisher waits.
  ASSERT_EQ(::kill(peer_->pid(), SIGSTOP), 0);
  std::this_thread::sleep_for(500ms);
  const std::uint64_t at_stop = sent.load();
  std::this_thread::sleep_for(200ms);
  EXPECT_LT(sent.load() - at_stop, 1'000'000u) << "sends should be held back by the full queue";
  const pid_t victim = peer_->pid();
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  ASSERT_TRUE(peer_->wait_exit(5s));
  // iceoryx leaves a killed process's socket and lock in /tmp: do not litter.
  for (const char* suffix : {"", ".lock"}) ::unlink(("/tmp/hacfrl_" + std::to_string(victim) + suffix).c_str());
  const auto killed = std::chrono::steady_clock::now();

  // RouDi notices the dead process (keep-alive timeout 1.5 s) and removes its inbox; the
  // blocked publish returns and the peer counts as gone.
  while (shm_->peer_state(2) != PeerState::gone && std::chrono::steady_clock::now() - killed < 15s)
    std::this_thread::sleep_for(5ms);
  const auto detect = std::chrono::steady_clock::now() - killed;
  ASSERT_EQ(shm_->peer_state(2), PeerState::gone);
  std::printf("[          ] peer declared gone %lld ms after SIGKILL\n",
              static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(detect).count()));
  EXPECT_LT(detect, 10s);

  // From now on sends fail at once and become dead letters.
  const std::uint64_t dead0 = sys_->stats().dead_letters;
  const std::uint64_t sent0 = sent.load();
  std::this_thread::sleep_for(100ms);
  EXPECT_GT(sent.load() - sent0, 1000u) << "sends to a gone peer must not block";
  EXPECT_GT(sys_->stats().dead_letters, dead0);
  stop.store(true, std::memory_order_release);  // release: pairs with the flood's acquire
  flood.join();

  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(shm_->flush());
  shm_->close();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  EXPECT_GT(shm_->stats().send_refused, 0u);
  // The peer's stream arrived whole and in order, and nothing was malformed.
  EXPECT_TRUE(sys_->await_idle(10s));  // the checker is done before `tally` goes away
  EXPECT_EQ(tally.received.load(), tally.expected);
  EXPECT_EQ(tally.out_of_order.load(), 0u);
  EXPECT_EQ(shm_->stats().chunks_rejected, 0u);
  peer_.reset();  // already reaped
}

// Two nodes in this one process (a transport each): what is sent before the peer's inbox
// exists is kept and delivered, in order, once it appears; a peer that never appears is
// given up after connect_timeout and its envelopes are counted, not silently lost.
TEST(ShmTransportBacklog, EarlySendsWaitForTheInboxAndLateOnesGiveUp) {
  if (!RoudiEnvironment::error().empty()) GTEST_SKIP() << "no RouDi available: " << RoudiEnvironment::error();
  std::string fleet = std::to_string(::getpid());
  fleet.insert(0, "b");
  ActorSystem a(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 3, .name = "a"});
  ActorSystem b(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 4, .name = "b"});
  Tally tally;
  tally.expected = 5000;
  auto done = tally.done.get_future();
  const ActorRef checker = b.spawn<Checker>(&tally);

  ShmOptions opt;
  opt.fleet = fleet;
  opt.connect_timeout = 3s;
  auto ta = ShmTransport::open(a, opt);
  ASSERT_TRUE(ta) << ta.error().message();
  ASSERT_TRUE(ta->connect(4));
  ASSERT_EQ(ta->peer_state(4), PeerState::connecting);
  for (std::uint64_t i = 0; i < tally.expected; ++i) a.send(checker, Seq{0, 0, i});
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(tally.received.load(), 0u);

  auto tb = ShmTransport::open(b, opt);  // node 4's inbox appears now
  ASSERT_TRUE(tb) << tb.error().message();
  ASSERT_EQ(done.wait_for(10s), std::future_status::ready) << "received " << tally.received.load();
  EXPECT_EQ(tally.out_of_order.load(), 0u);
  EXPECT_EQ(ta->peer_state(4), PeerState::connected);

  // Node 5 never comes: after connect_timeout its envelopes are dropped and counted, and
  // later sends fail at once (dead letters).
  opt.connect_timeout = 200ms;
  ActorSystem c(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 6, .name = "c"});
  auto tc = ShmTransport::open(c, opt);
  ASSERT_TRUE(tc) << tc.error().message();
  ASSERT_TRUE(tc->connect(5));
  const ActorRef nowhere(5, 1, 1);
  for (int i = 0; i < 10; ++i) c.send(nowhere, Seq{0, 0, 0});
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (tc->peer_state(5) != PeerState::gone && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(5ms);
  EXPECT_EQ(tc->peer_state(5), PeerState::gone);
  EXPECT_EQ(tc->stats().envelopes_dropped, 10u);
  const std::uint64_t dead = c.stats().dead_letters;
  c.send(nowhere, Seq{0, 0, 1});
  EXPECT_EQ(c.stats().dead_letters, dead + 1);
  auto late = tc->wait_connected(10ms);
  ASSERT_FALSE(late);
  EXPECT_EQ(late.error().code, TransportErrc::not_connected);
  EXPECT_NE(late.error().what.find('5'), std::string::npos);
}

// One node of one fleet has one inbox: a second transport opened as the same node (two
// processes given the same member index) is refused, with the holder's pid, until the first
// closes. Another fleet's node of that id is a different node.
TEST(ShmTransportNodes, ASecondTransportOfTheSameNodeIsRefusedUntilTheFirstCloses) {
  if (!RoudiEnvironment::error().empty())
    GTEST_SKIP() << "no RouDi available: " << RoudiEnvironment::error();
  ActorSystem a(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 9, .name = "a"});
  ActorSystem b(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 9, .name = "b"});
  ShmOptions opt;
  opt.fleet = "twice" + std::to_string(::getpid());
  auto first = ShmTransport::open(a, opt);
  ASSERT_TRUE(first) << first.error().message();
  auto second = ShmTransport::open(b, opt);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, TransportErrc::node_in_use);
  EXPECT_NE(second.error().what.find("node 9"), std::string::npos) << second.error().what;
  EXPECT_NE(second.error().what.find(std::to_string(::getpid())), std::string::npos)
      << second.error().what;
  ShmOptions other = opt;
  other.fleet += "x";
  EXPECT_TRUE(ShmTransport::open(b, other)) << "another fleet's node 9";
  first->close();
  auto again = ShmTransport::open(b, opt);
  EXPECT_TRUE(again) << again.error().message();
}

// A wait for peers ends as soon as its cancel flag is set (a signal handler's), not at its
// timeout.
TEST(ShmTransportNodes, WaitsForPeersEndWhenCancelled) {
  if (!RoudiEnvironment::error().empty())
    GTEST_SKIP() << "no RouDi available: " << RoudiEnvironment::error();
  ActorSystem a(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 10, .name = "a"});
  ShmOptions opt;
  opt.fleet = "cancel" + std::to_string(::getpid());
  auto t = ShmTransport::open(a, opt);
  ASSERT_TRUE(t) << t.error().message();
  ASSERT_TRUE(t->connect(11));
  std::atomic<bool> cancel{false};
  std::thread setter([&] {
    std::this_thread::sleep_for(100ms);
    cancel.store(true);
  });
  const auto start = std::chrono::steady_clock::now();
  auto w = t->wait_connected(60s, &cancel);
  auto r = t->receive_control(11, 60s, &cancel);
  const auto took = std::chrono::steady_clock::now() - start;
  setter.join();
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().code, TransportErrc::cancelled);
  EXPECT_NE(w.error().what.find("11"), std::string::npos) << w.error().what;
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, TransportErrc::cancelled);
  EXPECT_LT(took, 30s);
  // Not cancelled: the timeout still applies.
  std::atomic<bool> never{false};
  auto late = t->wait_connected(20ms, &never);
  ASSERT_FALSE(late);
  EXPECT_EQ(late.error().code, TransportErrc::not_connected);
}

TEST(ShmTransportOptions, BadOptionsAreRejectedWithTheirName) {
  if (!RoudiEnvironment::error().empty()) GTEST_SKIP() << "no RouDi available: " << RoudiEnvironment::error();
  ActorSystem a(SystemConfig{.mode = ClockMode::wall, .workers = 1, .node = 7, .name = "a"});
  ShmOptions bad_fleet;
  bad_fleet.fleet = "no spaces";
  auto r1 = ShmTransport::open(a, bad_fleet);
  ASSERT_FALSE(r1);
  EXPECT_EQ(r1.error().code, TransportErrc::bad_option);
  EXPECT_NE(r1.error().what.find("fleet"), std::string::npos);
  ShmOptions bad_queue;
  bad_queue.inbox_capacity = 1000;
  auto r2 = ShmTransport::open(a, bad_queue);
  ASSERT_FALSE(r2);
  EXPECT_NE(r2.error().what.find("inbox_capacity"), std::string::npos);
  ShmOptions ok;
  ok.fleet = "opt" + std::to_string(::getpid());
  auto t = ShmTransport::open(a, ok);
  ASSERT_TRUE(t) << t.error().message();
  EXPECT_EQ(t->connect(7).error().code, TransportErrc::invalid_node);  // itself
  EXPECT_EQ(t->connect(0).error().code, TransportErrc::invalid_node);
  EXPECT_EQ(t->connect(2000).error().code, TransportErrc::invalid_node);
}

}  // namespace
}  // namespace hac::transport::test
