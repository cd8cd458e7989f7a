#include "hac/fleet/task.hpp"

#include <algorithm>
#include <cmath>

#include "hac/fleet/bid.hpp"
#include "hac/fleet/world.hpp"

namespace hac::fleet {

namespace {
std::chrono::nanoseconds secs(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(s * 1e9)));
}
}  // namespace

Task::Task(World* world, const AuctionParams* auction, ActorRef dispatcher, TaskInfo info, RobotId preassigned,
           ActorRef source)
    : world_(world), auction_(auction), dispatcher_(dispatcher), info_(info), preassigned_(preassigned),
      source_(source), backoff_(auction->backoff_initial) {}

double Task::now_s(const Context& ctx) const { return static_cast<double>(ctx.now().count()) * 1e-9; }

void Task::on_start(Context& ctx) {
  TaskRecord& rec = world_->task_record(info_.id);  // created by the task source
  rec.info = info_;
  rec.actor = ctx.self();
  world_->count_created();
  world_->record({info_.created, static_cast<std::uint8_t>(EventKind::task_created), info_.id, info_.pickup,
                  static_cast<double>(info_.drop), ctx.self_logical()});
  if (info_.deadline > info_.created) ctx.schedule(secs(info_.deadline - now_s(ctx)), DeadlineReached{});
  if (preassigned_ != no_robot) {
    ++round_;
    rec.first_announce = now_s(ctx);
    bids_.assign(1, Bid{info_.id, preassigned_, round_, 0.0});
    next_bid_ = 0;
    award_next(ctx);
  } else if (dispatcher_) {
    ctx.send(dispatcher_, TaskOpen{info_});
  } else {
    announce(ctx);
  }
}

void Task::announce(Context& ctx) {
  ++round_;  // a pending Reannounce, BidDeadline or Bid of an earlier round is void
  // Admission: into a crowd (a jam along an edge at 30% of the free cells), another robot
  // only makes it worse; the task waits for it to thin out, or for its deadline.
  if (world_->crowded(info_.pickup, auction_->crowd_limit, auction_->crowd_radius) ||
      world_->crowded(info_.drop, auction_->crowd_limit, auction_->crowd_radius)) {
    ++world_->task_record(info_.id).crowd_holds;
    ctx.schedule(secs(auction_->crowd_wait), Reannounce{round_});
    return;
  }
  bids_.clear();
  next_bid_ = 0;
  collecting_ = true;
  // R_b shrinks with the congestion around the pickup (robots within R_max, over C_max).
  const double in_rmax = world_->count_within(info_.pickup, auction_->r_max);
  double radius = bidding_radius(*auction_, in_rmax);
  if (unanswered_ > 0) {
    const double whole_map = static_cast<double>(world_->map().rows() + world_->map().cols());
    radius = std::min(std::max(radius, whole_map), radius * std::ldexp(1.0, static_cast<int>(std::min(unanswered_, 16u))));
  }
  const auto congestion = static_cast<float>(congestion_ratio(*auction_, in_rmax));
  thread_local std::vector<RobotId> hearers;
  world_->robots_within(info_.pickup, radius, hearers);
  last_hearers_ = hearers.size();
  const Announce a{info_, congestion, round_};
  for (RobotId r : hearers) world_->radio_send(ctx, world_->robot_ref(r), a, info_.pickup, world_->position(r));
  TaskRecord& rec = world_->task_record(info_.id);
  if (rec.first_announce < 0) {
    rec.first_announce = now_s(ctx);
    rec.wall_announce_ns = std::chrono::steady_clock::now().time_since_epoch().count();
  }
  ++rec.announcements;
  world_->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::announce), info_.id,
                  static_cast<std::uint32_t>(hearers.size()), radius, ctx.self_logical()});
  ctx.schedule(secs(world_->reply_window(auction_->bid_window)), BidDeadline{round_});
}

void Task::on(Context&, const Bid& b) {
  if (!collecting_ || b.round != round_ || awarded_ || done_) return;  // late or stale
  bids_.push_back(b);
  ++world_->task_record(info_.id).bids;
}

void Task::on(Context& ctx, const BidDeadline& d) {
  if (d.round != round_ || awarded_ || done_) return;
  collecting_ = false;
  // Lowest cost first, ties to the lower robot id: the same bids give the same winner.
  std::sort(bids_.begin(), bids_.end(),
            [](const Bid& x, const Bid& y) { return x.cost != y.cost ? x.cost < y.cost : x.robot < y.robot; });
  next_bid_ = 0;
  award_next(ctx);
}

void Task::award_next(Context& ctx) {
  while (next_bid_ < bids_.size() && world_->robot_lost(bids_[next_bid_].robot)) ++next_bid_;  // gone: no answer
  if (next_bid_ >= bids_.size()) {
    backoff(ctx);
    return;
  }
  send_award(ctx, 0);
}

void Task::send_award(Context& ctx, std::uint32_t attempt) {
  const Bid& b = bids_[next_bid_];
  world_->radio_send(ctx, world_->robot_ref(b.robot), Award{info_, ctx.self(), b.cost}, info_.pickup,
                     world_->position(b.robot));
  if (world_->radio_on()) ctx.schedule(secs(world_->radio_timeout()), AwardTimeout{round_, next_bid_, attempt});
}

void Task::on(Context& ctx, const AwardTimeout& t) {
  if (done_ || awarded_ || t.round != round_ || t.bid != next_bid_ || next_bid_ >= bids_.size()) return;
  if (t.attempt + 1 >= max_award_attempts) {  // no answer at all: as if it had declined
    ++next_bid_;
    award_next(ctx);
    return;
  }
  send_award(ctx, t.attempt + 1);
}

void Task::on(Context& ctx, const RobotsLost&) {
  if (done_ || awarded_ || collecting_ || next_bid_ >= bids_.size()) return;
  if (world_->robot_lost(bids_[next_bid_].robot)) award_next(ctx);  // skips it
}

void Task::finish(Context& ctx) {
  // Over a lossy radio a robot resends its Delivered until it hears our ack: stay a while.
  if (world_->radio_on()) {
    ctx.schedule(secs(60 * world_->radio_timeout() + 10), Linger{});
  } else {
    ctx.stop();
  }
}

void Task::on(Context& ctx, const Linger&) { ctx.stop(); }

void Task::on(Context& ctx, const AwardReply& r) {
  if (done_ || awarded_) return;
  if (next_bid_ >= bids_.size() || r.robot != bids_[next_bid_].robot) return;  // not the one asked
  TaskRecord& rec = world_->task_record(info_.id);
  if (r.accepted) {
    awarded_ = true;
    rec.state = TaskRecord::State::awarded;
    rec.awarded = now_s(ctx);
    rec.wall_award_ns = std::chrono::steady_clock::now().time_since_epoch().count();
    rec.robot = r.robot;
    rec.winning_bid = bids_[next_bid_].cost;
    rec.final_bids.clear();
    for (const Bid& b : bids_) rec.final_bids.emplace_back(b.robot, b.cost);
    return;
  }
  ++rec.rejections;
  world_->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::decline), info_.id, r.robot, 0, ctx.self_logical()});
  // Dealt (round robin) to a robot that cannot get there at all: it expires, and that robot
  // gets its next errand, as the rule has it. (Offered to the others instead, an errand no
  // robot can reach was announced until the horizon while its robot stood idle.)
  if (r.unreachable && preassigned_ != no_robot) {
    rec.unreachable = true;
    expire(ctx);
    return;
  }
  ++next_bid_;
  award_next(ctx);
}

void Task::backoff(Context& ctx) {
  if (last_hearers_ < few_hearers) ++unanswered_;
  ctx.schedule(secs(backoff_), Reannounce{round_});
  backoff_ = std::min(backoff_ * 2, auction_->backoff_max);
}

void Task::on(Context& ctx, const Reannounce& r) {
  if (r.round != round_ || awarded_ || done_) return;
  announce(ctx);
}

void Task::on(Context& ctx, const Assigned& a) {
  if (world_->radio_on() && ctx.sender() && ctx.sender() != dispatcher_)  // from an edge server
    world_->radio_send(ctx, ctx.sender(), TaskAck{info_.id}, info_.pickup, world_->edge_cell(info_.pickup));
  if (done_) return;
  if (awarded_) {  // reallocated by an edge server (Phase 2): a new robot carries it now
    world_->task_record(info_.id).robot = a.robot;
    return;
  }
  awarded_ = true;
  TaskRecord& rec = world_->task_record(info_.id);
  rec.state = TaskRecord::State::awarded;
  rec.awarded = now_s(ctx);
  if (rec.first_announce < 0) rec.first_announce = info_.created;
  rec.robot = a.robot;
  rec.winning_bid = a.cost;
}

void Task::on(Context& ctx, const GiveBack& g) {
  if (world_->radio_on() && ctx.sender())
    world_->radio_send(ctx, ctx.sender(), TaskAck{info_.id}, info_.pickup, world_->position(g.robot));
  TaskRecord& rec = world_->task_record(info_.id);
  if (done_ || !awarded_ || rec.robot != g.robot) return;
  // A robot in front of its pickup or drop found it held by a body: every robot would.
  if (g.blocked) {
    rec.blocked = true;
    expire(ctx);
    return;
  }
  // Back to the market: a fresh round, as if it had just arrived.
  awarded_ = false;
  unanswered_ = 0;
  rec.state = TaskRecord::State::open;
  rec.robot = no_robot;
  // Past the deadline nobody holds it any more: it expires, as an open task does at its
  // deadline. (Before, it went back to the market with its DeadlineReached already spent, and
  // a task that nobody bid for was announced until the horizon.)
  if (now_s(ctx) >= info_.deadline) {
    expire(ctx);
    return;
  }
  backoff_ = auction_->backoff_initial;
  if (dispatcher_) {
    ctx.send(dispatcher_, TaskOpen{info_});
  } else {
    announce(ctx);
  }
}

void Task::on(Context& ctx, const Delivered& d) {
  if (world_->radio_on() && ctx.sender())
    world_->radio_send(ctx, ctx.sender(), TaskAck{info_.id}, info_.pickup, world_->position(d.robot));
  if (done_) return;
  done_ = true;
  TaskRecord& rec = world_->task_record(info_.id);
  rec.completed = d.time;
  rec.energy = d.energy;
  rec.state = d.time <= info_.deadline ? TaskRecord::State::on_time : TaskRecord::State::late;
  world_->count_completed();
  world_->record({d.time, static_cast<std::uint8_t>(EventKind::delivered), info_.id, d.robot, d.energy,
                  ctx.self_logical()});
  if (source_) ctx.send(source_, TaskDone{info_.id, d.robot});
  finish(ctx);
}

void Task::on(Context& ctx, const RobotFailed& f) {
  if (world_->radio_on() && ctx.sender())
    world_->radio_send(ctx, ctx.sender(), TaskAck{info_.id}, info_.pickup, world_->edge_cell(info_.pickup));
  TaskRecord& rec = world_->task_record(info_.id);
  if (done_ || !awarded_ || rec.robot != f.robot) return;
  lost_ = true;
  world_->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::lost), info_.id, f.robot, 0, ctx.self_logical()});
  if (now_s(ctx) >= info_.deadline) on(ctx, DeadlineReached{});
}

void Task::ask_holder(Context& ctx, std::uint32_t attempt) {
  const RobotId r = world_->task_record(info_.id).robot;
  if (r == no_robot) return;
  world_->radio_send(ctx, world_->robot_ref(r), HoldQuery{info_.id}, info_.pickup, world_->position(r));
  const double wait = std::max(1.0, world_->radio_on() ? 2 * world_->radio_timeout() : 0.0);
  ctx.schedule(secs(wait), HoldCheck{hold_seq_, attempt});
}

void Task::on(Context& ctx, const HoldReply& r) {
  if (done_ || !awarded_ || r.robot != world_->task_record(info_.id).robot) return;
  ++hold_seq_;  // answered: the pending check is void
  if (!r.held) {
    lost_ = true;
    expire(ctx);
    return;
  }
  ctx.schedule(secs(30), HoldCheck{hold_seq_, 0});  // held: ask again later (it may fail yet)
}

void Task::on(Context& ctx, const HoldCheck& c) {
  if (done_ || !awarded_ || c.seq != hold_seq_) return;
  // Enough unanswered queries that a live robot behind a lossy radio is wrongly given up
  // with odds below 1e-6 (a query and its answer both have to pass).
  const double loss = world_->radio_on() ? world_->config().network.loss : 0.0;
  const double miss = 1 - (1 - loss) * (1 - loss);
  const auto attempts =
      miss > 0 ? std::max(max_hold_attempts, static_cast<std::uint32_t>(World::tries_for_rare_failure(miss)))
               : max_hold_attempts;
  if (c.attempt >= attempts) {  // its robot does not answer: gone, or cut off
    lost_ = true;
    expire(ctx);
    return;
  }
  ask_holder(ctx, c.attempt + 1);
}

void Task::on(Context& ctx, const DeadlineReached&) {
  // An awarded task is still delivered, late if need be, unless its load went down with a
  // failed robot; with heartbeats on, its robot is asked from now on whether it still holds it.
  if (done_) return;
  if (awarded_ && !lost_) {
    if (world_->config().faults.heartbeats) ask_holder(ctx, 0);
    return;
  }
  expire(ctx);
}

void Task::expire(Context& ctx) {
  if (done_) return;
  if (lost_) world_->task_record(info_.id).lost = true;
  done_ = true;
  world_->task_record(info_.id).state = TaskRecord::State::expired;
  world_->count_expired();
  if (dispatcher_) ctx.send(dispatcher_, Assigned{info_.id, no_robot, 0});  // withdraw
  world_->record({now_s(ctx), static_cast<std::uint8_t>(EventKind::expired), info_.id, 0, 0, ctx.self_logical()});
  // Round robin: the robot it was dealt to gets its next errand.
  if (source_ && preassigned_ != no_robot) ctx.send(source_, TaskDone{info_.id, preassigned_});
  finish(ctx);
}

}  // namespace hac::fleet
