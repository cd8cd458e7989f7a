#include "hac/runtime/process_group.hpp"

#include <algorithm>
#include <cstring>

namespace hac {

namespace {

/// Every message of the protocol starts with this; a message longer than a piece is sent as
/// several, each with its offset.
struct Head {
  std::uint32_t tag = 0x50534B4C;  // "LKSP"
  std::uint8_t kind = 0;
  std::uint8_t pad[3]{};
  std::uint64_t round = 0;
  std::uint32_t about = 0;  ///< Recover: the lost member
  std::uint32_t pad2 = 0;
  std::uint64_t total = 0;   ///< bytes of the whole message
  std::uint64_t offset = 0;  ///< of this piece
};

template <class T>
void put(std::vector<std::byte>& out, const T& v) {
  const auto* p = reinterpret_cast<const std::byte*>(&v);
  out.insert(out.end(), p, p + sizeof v);
}

struct Reader {
  std::span<const std::byte> in;
  std::size_t at = 0;
  template <class T>
  bool get(T& v) {
    if (in.size() - at < sizeof v) return false;
    std::memcpy(&v, in.data() + at, sizeof v);
    at += sizeof v;
    return true;
  }
};

}  // namespace

LockstepGroup::LockstepGroup(std::uint32_t index, std::uint32_t size, bool tolerate_loss)
    : index_(index), size_(size), tolerate_loss_(tolerate_loss), peers_(size) {}

bool LockstepGroup::fail(std::string why) {
  if (error_.empty()) error_ = std::move(why);
  return false;
}

bool LockstepGroup::send_message(std::uint32_t to, Kind kind, std::uint64_t round, std::uint32_t about,
                                 std::span<const std::byte> data) {
  std::vector<std::byte> piece;
  std::size_t at = 0;
  do {
    const std::size_t n = std::min(max_piece, data.size() - at);
    Head h;
    h.kind = static_cast<std::uint8_t>(kind);
    h.round = round;
    h.about = about;
    h.total = data.size();
    h.offset = at;
    piece.clear();
    put(piece, h);
    piece.insert(piece.end(), data.begin() + static_cast<std::ptrdiff_t>(at),
                 data.begin() + static_cast<std::ptrdiff_t>(at + n));
    if (!post(to, piece)) return false;
    at += n;
  } while (at < data.size());
  return true;
}

std::expected<LockstepGroup::Message, LockstepGroup::LinkError> LockstepGroup::read_message(std::uint32_t from) {
  Message m;
  std::uint64_t total = 0;
  bool first = true;
  do {
    auto piece = take(from);
    if (!piece) return std::unexpected(piece.error());
    Head h;
    const auto bad = [&](const std::string& what) {
      return std::unexpected(LinkError{false, "process group member " + std::to_string(from) + ": " + what +
                                                  " (the members disagree on the run)"});
    };
    if (piece->size() < sizeof h) return bad("a message of " + std::to_string(piece->size()) + " bytes");
    std::memcpy(&h, piece->data(), sizeof h);
    if (h.tag != Head{}.tag || h.kind < 1 || h.kind > 3) return bad("not a lockstep message");
    if (first) {
      m.kind = static_cast<Kind>(h.kind);
      m.round = h.round;
      m.about = h.about;
      total = h.total;
      if (total > (std::uint64_t{1} << 34)) return bad("a message of " + std::to_string(total) + " bytes");
      m.data.reserve(static_cast<std::size_t>(total));
      first = false;
    } else if (static_cast<Kind>(h.kind) != m.kind || h.round != m.round || h.total != total) {
      return bad("a message interleaved with another");
    }
    if (h.offset != m.data.size() || piece->size() - sizeof h > total - m.data.size())
      return bad("a piece out of place");
    m.data.insert(m.data.end(), piece->begin() + sizeof h, piece->end());
  } while (m.data.size() < total);
  return m;
}

std::optional<std::int64_t> LockstepGroup::agree_next(std::int64_t proposal,
                                                      const std::function<std::int64_t()>& refresh) {
  refresh_ = &refresh;
  auto got = round_trip(Kind::sync, std::as_bytes(std::span(&proposal, 1)));
  refresh_ = nullptr;
  if (!got) return std::nullopt;
  std::int64_t best = INT64_MAX;
  for (std::uint32_t i = 0; i < size_; ++i) {
    const auto& v = (*got)[i];
    if (!v) continue;
    std::int64_t t = 0;
    if (v->size() != sizeof t) {
      fail("process group member " + std::to_string(i) + ": expected a time agreement, got " +
           std::to_string(v->size()) + " bytes (the members disagree on the run)");
      return std::nullopt;
    }
    std::memcpy(&t, v->data(), sizeof t);
    best = std::min(best, t);
  }
  return best;
}

std::optional<ProcessGroup::Gathered> LockstepGroup::exchange(std::span<const std::byte> bytes) {
  return round_trip(Kind::exchange, bytes);
}

std::optional<ProcessGroup::Gathered> LockstepGroup::round_trip(Kind kind, std::span<const std::byte> mine) {
  if (!error_.empty()) return std::nullopt;
  const std::uint64_t r = round_;
  kind_now_ = kind;
  for (std::uint32_t i = 0; i < size_; ++i)
    if (i != index_ && !peers_[i].lost) send_message(i, kind, r, 0, mine);  // a gone peer is found below
  Gathered out(size_);
  for (std::uint32_t i = 0; i < size_; ++i) {
    if (i == index_) continue;
    Peer& p = peers_[i];
    for (;;) {
      if (auto it = p.held.find(r); it != p.held.end()) {
        out[i] = it->second;
        break;
      }
      if (p.lost_from <= r) break;  // lost before this round: nothing from it
      if (p.lost) {
        fail("process group member " + std::to_string(i) + ": lost, and its round " + std::to_string(r) +
             " is missing");
        return std::nullopt;
      }
      auto m = read_message(i);
      if (!m) {
        if (m.error().gone) {
          if (!recover(i)) return std::nullopt;
          continue;
        }
        fail("process group member " + std::to_string(i) + ": " + m.error().why);
        return std::nullopt;
      }
      if (m->kind == Kind::recover) {
        if (!parse_recover(i, *m) || !recover(m->about)) return std::nullopt;
        continue;
      }
      if (m->kind != kind || m->round != r) {
        fail("process group member " + std::to_string(i) + ": round " + std::to_string(m->round) + ", expected " +
             std::to_string(r) + (m->kind != kind ? " of another kind" : "") + " (the members disagree on the run)");
        return std::nullopt;
      }
      p.held[r] = std::move(m->data);
    }
  }
  // Proposals given again in a Recover replace the ones sent before it.
  if (kind == Kind::sync) {
    for (std::uint32_t i = 0; i < size_; ++i)
      if (i != index_ && peers_[i].fresh_round == r && out[i]) {
        out[i]->resize(sizeof(std::int64_t));
        std::memcpy(out[i]->data(), &peers_[i].fresh, sizeof(std::int64_t));
      }
  }
  out[index_].emplace(mine.begin(), mine.end());
  if (kind == Kind::sync && my_fresh_round_ == r) std::memcpy(out[index_]->data(), &my_fresh_, sizeof my_fresh_);
  // Keep this round's messages one more round (a Recover may relay a lost member's).
  for (Peer& p : peers_)
    while (!p.held.empty() && p.held.begin()->first < r) p.held.erase(p.held.begin());
  ++round_;
  return out;
}

bool LockstepGroup::parse_recover(std::uint32_t from, const Message& m) {
  const auto bad = [&] {
    return fail("process group member " + std::to_string(from) + ": a malformed recovery message");
  };
  if (m.about >= size_ || m.about == from) return bad();
  if (m.about == index_) return fail("process group member " + std::to_string(from) + " says this member is lost");
  RecoverState s;
  Reader rd{m.data};
  std::uint8_t has_fresh = 0;
  std::int64_t fresh = 0;
  std::uint32_t count = 0;
  if (!rd.get(s.round) || !rd.get(has_fresh) || !rd.get(fresh) || !rd.get(count) || count > 4) return bad();
  if (has_fresh) s.fresh = fresh;
  for (std::uint32_t i = 0; i < count; ++i) {
    std::uint64_t round = 0, len = 0;
    if (!rd.get(round) || !rd.get(len) || len > m.data.size() - rd.at) return bad();
    s.relayed[round].assign(m.data.begin() + static_cast<std::ptrdiff_t>(rd.at),
                            m.data.begin() + static_cast<std::ptrdiff_t>(rd.at + len));
    rd.at += len;
  }
  if (rd.at != m.data.size()) return bad();
  Peer& p = peers_[from];
  if (p.recover) return fail("process group member " + std::to_string(from) + ": two recoveries at once");
  p.recover = std::move(s);
  return true;
}

bool LockstepGroup::recover(std::uint32_t lost) {
  if (!tolerate_loss_) return fail("process group member " + std::to_string(lost) + " is gone");
  Peer& gone = peers_[lost];
  if (gone.lost) return fail("process group member " + std::to_string(lost) + ": lost twice");
  for (std::uint32_t i = 0; i < size_; ++i)
    if (i != lost && peers_[i].lost && peers_[i].lost_from == UINT64_MAX)
      return fail("process group: members " + std::to_string(i) + " and " + std::to_string(lost) +
                  " lost at once (one loss at a time is supported)");
  gone.lost = true;
  // Mine: where I am, my proposal again, and what I have of the lost member.
  const std::uint64_t r = round_;
  RecoverState me;
  me.round = r;
  if (kind_now_ == Kind::sync && refresh_ != nullptr && *refresh_) me.fresh = (*refresh_)();
  for (const auto& [round, data] : gone.held) me.relayed[round] = data;
  std::vector<std::byte> body;
  put(body, me.round);
  put(body, static_cast<std::uint8_t>(me.fresh ? 1 : 0));
  put(body, me.fresh.value_or(INT64_MAX));
  put(body, static_cast<std::uint32_t>(me.relayed.size()));
  for (const auto& [round, data] : me.relayed) {
    put(body, round);
    put(body, static_cast<std::uint64_t>(data.size()));
    body.insert(body.end(), data.begin(), data.end());
  }
  for (std::uint32_t i = 0; i < size_; ++i)
    if (i != index_ && !peers_[i].lost) send_message(i, Kind::recover, r, lost, body);
  // Theirs: read each survivor up to its Recover, keeping the rounds before it.
  for (std::uint32_t j = 0; j < size_; ++j) {
    if (j == index_ || peers_[j].lost) continue;
    Peer& p = peers_[j];
    while (!p.recover) {
      auto m = read_message(j);
      if (!m) {
        if (m.error().gone)
          return fail("process group: members " + std::to_string(lost) + " and " + std::to_string(j) +
                      " lost at once (one loss at a time is supported)");
        return fail("process group member " + std::to_string(j) + ": " + m.error().why);
      }
      if (m->kind == Kind::recover) {
        if (m->about != lost)
          return fail("process group: members " + std::to_string(lost) + " and " + std::to_string(m->about) +
                      " lost at once (one loss at a time is supported)");
        if (!parse_recover(j, *m)) return false;
        continue;
      }
      if (m->round < r || m->round > r + 1)
        return fail("process group member " + std::to_string(j) + ": round " + std::to_string(m->round) +
                    " during the recovery at round " + std::to_string(r));
      p.held[m->round] = std::move(m->data);
    }
  }
  // Everyone has everyone's Recover: the same decision everywhere.
  std::uint64_t lowest = me.round;
  std::map<std::uint64_t, std::vector<std::byte>> relayed = me.relayed;
  for (std::uint32_t j = 0; j < size_; ++j) {
    if (j == index_ || peers_[j].lost) continue;
    lowest = std::min(lowest, peers_[j].recover->round);
    for (auto& [round, data] : peers_[j].recover->relayed) relayed.emplace(round, data);
  }
  std::uint64_t first_missing = lowest;
  if (!relayed.empty()) first_missing = std::max(first_missing, relayed.rbegin()->first + 1);
  gone.held = std::move(relayed);
  gone.lost_from = first_missing;
  for (std::uint32_t j = 0; j < size_; ++j) {
    if (j == index_ || peers_[j].lost) continue;
    Peer& p = peers_[j];
    if (p.recover->round == first_missing && p.recover->fresh) {
      p.fresh_round = first_missing;
      p.fresh = *p.recover->fresh;
    }
    p.recover.reset();
  }
  if (me.round == first_missing && me.fresh) {
    my_fresh_round_ = first_missing;
    my_fresh_ = *me.fresh;
  }
  losses_.push_back({lost, first_missing});
  return true;
}

}  // namespace hac
