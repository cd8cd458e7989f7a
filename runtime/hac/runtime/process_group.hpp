#pragma once
/// \file
/// A group of actor systems, one per process, that run one deterministic virtual-time
/// simulation together (conservative lockstep). Between two epochs each member's
/// coordinator calls agree_next(): every member proposes the earliest time it has mail for
/// (including mail it has sent to other members), all of them learn the minimum, and the
/// next epoch runs at that time everywhere. Between runs the program can exchange() data
/// with the others. Every agreement and every exchange is one numbered *round*; the group's
/// messages travel in order with the envelopes, so when a member has heard every other
/// member in a round it has also received every envelope they sent before.
///
/// A member whose process ends (killed, crashed) is *lost*: the others agree on the first
/// round it is missing from (LockstepGroup), so all of them see the same rounds with it
/// and the same rounds without it, and go on. What the lost member ran is gone; the program
/// decides what to do about it (losses()).
///
/// The runtime defines the interface and the protocol (LockstepGroup); a transport supplies
/// the links (the shared-memory one: hac::transport::ShmProcessGroup). Design:
/// docs/design/runtime.md, "Virtual time across processes".

#include <cstddef>
#include <cstdint>
#include <expected>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hac/runtime/actor_id.hpp"

namespace hac {

class ProcessGroup {
 public:
  /// A member lost, and the first round it took no part in.
  struct Loss {
    std::uint32_t member = 0;
    std::uint64_t round = 0;
    bool operator==(const Loss&) const = default;
  };
  /// What each member sent in one exchange, by member (nothing from a lost member).
  using Gathered = std::vector<std::optional<std::vector<std::byte>>>;

  virtual ~ProcessGroup() = default;
  /// This member's index, 0 .. size()-1 (0 leads: it writes the results).
  virtual std::uint32_t index() const = 0;
  virtual std::uint32_t size() const = 0;
  /// The actor-system node of member `i`.
  virtual NodeId node_of(std::uint32_t i) const = 0;
  /// Called by ActorSystem::run() between epochs: sends `proposal` (ns, INT64_MAX = none)
  /// to every member, waits for theirs and returns the minimum; nullopt if the group broke
  /// (then error() says why). If a member is lost during the round, `refresh` is asked
  /// for the proposal again (envelopes from the lost member may have come meanwhile).
  virtual std::optional<std::int64_t> agree_next(std::int64_t proposal,
                                                 const std::function<std::int64_t()>& refresh) = 0;
  /// Sends `bytes` to every member and returns what each sent (this member's own slot
  /// holds `bytes`); nullopt if the group broke.
  virtual std::optional<Gathered> exchange(std::span<const std::byte> bytes) = 0;
  /// The members lost so far, in the order they were found lost.
  virtual std::vector<Loss> losses() const = 0;
  /// Why the group broke, empty while it works.
  virtual std::string error() const = 0;
  /// Rounds completed so far (agreements and exchanges).
  virtual std::uint64_t rounds() const = 0;
};

/// The lockstep protocol over point-to-point links that a transport provides (post, take).
///
/// Losing a member: a member that finds a peer gone (take() says so) sends every other
/// member a Recover message (the round it is in, its proposal again, and the lost member's
/// messages it has from that round and the one before) and reads each of them up to
/// theirs; one that reads a Recover first does the same. Members are never more than one
/// round apart, so with everyone's Recover each knows the same set of the lost member's
/// messages: it took part in every round some member has its message for, and in none
/// after. Rounds it took part in complete with its message (relayed); the first round
/// without it completes without, from the proposals refreshed in the Recovers. One loss
/// at a time: a second member lost while the group recovers from the first breaks it.
class LockstepGroup : public ProcessGroup {
 public:
  std::uint32_t index() const override { return index_; }
  std::uint32_t size() const override { return size_; }
  std::optional<std::int64_t> agree_next(std::int64_t proposal, const std::function<std::int64_t()>& refresh) override;
  std::optional<Gathered> exchange(std::span<const std::byte> bytes) override;
  std::vector<Loss> losses() const override { return losses_; }
  std::string error() const override { return error_; }
  std::uint64_t rounds() const override { return round_; }

 protected:
  /// Why take() returned nothing: the peer is `gone` (its process ended), or the link broke
  /// otherwise (silence past a bound, a closed transport).
  struct LinkError {
    bool gone = false;
    std::string why;
  };
  /// `tolerate_loss` false: a lost member breaks the group (the old behaviour).
  LockstepGroup(std::uint32_t index, std::uint32_t size, bool tolerate_loss);
  /// Sends one message (at most max_piece() + header bytes) to member `to`, in order with
  /// everything sent to it before. False if it is gone (the loss is found by take()).
  virtual bool post(std::uint32_t to, std::span<const std::byte> bytes) = 0;
  /// The next message from member `from`, in order; blocks.
  virtual std::expected<std::vector<std::byte>, LinkError> take(std::uint32_t from) = 0;
  static constexpr std::size_t max_piece = 512 * 1024;

 private:
  enum class Kind : std::uint8_t { sync = 1, exchange = 2, recover = 3 };
  struct Message {
    Kind kind = Kind::sync;
    std::uint64_t round = 0;
    std::uint32_t about = 0;
    std::vector<std::byte> data;
  };
  /// What a member said in its Recover.
  struct RecoverState {
    std::uint64_t round = 0;
    std::optional<std::int64_t> fresh;  ///< its proposal again (a sync round)
    std::map<std::uint64_t, std::vector<std::byte>> relayed;  ///< the lost member's messages
  };
  struct Peer {
    bool lost = false;
    std::uint64_t lost_from = UINT64_MAX;
    std::map<std::uint64_t, std::vector<std::byte>> held;  ///< by round; kept a round for relaying
    std::optional<RecoverState> recover;                   ///< read during the current recovery
    std::uint64_t fresh_round = UINT64_MAX;                ///< its Recover's proposal replaces this round's
    std::int64_t fresh = INT64_MAX;
  };
  std::optional<Gathered> round_trip(Kind kind, std::span<const std::byte> mine);
  bool send_message(std::uint32_t to, Kind kind, std::uint64_t round, std::uint32_t about,
                    std::span<const std::byte> data);
  std::expected<Message, LinkError> read_message(std::uint32_t from);
  /// Member `lost` is gone: the recovery above. False if the group broke.
  bool recover(std::uint32_t lost);
  bool parse_recover(std::uint32_t from, const Message& m);
  bool fail(std::string why);

  std::uint32_t index_, size_;
  bool tolerate_loss_;
  std::uint64_t round_ = 0;
  std::vector<Peer> peers_;
  std::vector<Loss> losses_;
  std::string error_;
  // The round in progress.
  Kind kind_now_ = Kind::sync;
  const std::function<std::int64_t()>* refresh_ = nullptr;
  std::uint64_t my_fresh_round_ = UINT64_MAX;
  std::int64_t my_fresh_ = INT64_MAX;
};

}  // namespace hac
