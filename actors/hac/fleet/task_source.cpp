#include "hac/fleet/task_source.hpp"

#include <algorithm>
#include <cmath>

#include "hac/fleet/task.hpp"
#include "hac/fleet/world.hpp"

namespace hac::fleet {

Stations find_stations(const mapping::GridMap& map) {
  Stations s;
  s.pick = map.cells_of(mapping::Terrain::pick);
  s.drop = map.cells_of(mapping::Terrain::drop);
  std::array<CellIndex, 4> nb{};
  if (s.pick.empty()) {  // shelf faces: passable cells beside an obstacle
    for (std::size_t i = 0; i < map.size(); ++i) {
      const auto c = static_cast<CellIndex>(i);
      if (!map.passable(c)) continue;
      const mapping::Cell rc = map.cell(c);
      const mapping::Cell around[4] = {{rc.row - 1, rc.col}, {rc.row + 1, rc.col}, {rc.row, rc.col - 1}, {rc.row, rc.col + 1}};
      for (const mapping::Cell& a : around)
        if (map.in_bounds(a) && !map.passable(a)) {
          s.pick.push_back(c);
          break;
        }
    }
  }
  if (s.drop.empty()) {  // the outer columns
    for (std::size_t i = 0; i < map.size(); ++i) {
      const auto c = static_cast<CellIndex>(i);
      const std::int32_t col = map.cell(c).col;
      if (map.passable(c) && (col < 3 || col >= map.cols() - 3)) s.drop.push_back(c);
    }
  }
  (void)nb;
  auto all = [&] {
    std::vector<CellIndex> v;
    for (std::size_t i = 0; i < map.size(); ++i)
      if (map.passable(static_cast<CellIndex>(i))) v.push_back(static_cast<CellIndex>(i));
    return v;
  };
  if (s.pick.empty()) s.pick = all();
  if (s.drop.empty()) s.drop = all();
  return s;
}

namespace {

struct Draw {
  SplitMix64 rng;
  double uniform(double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }
  double exponential(double rate) { return -std::log(1.0 - rng.uniform()) / rate; }
  CellIndex pick_from(const std::vector<CellIndex>& v) { return v[rng.below(v.size())]; }
};

void fill_common(const TaskParams& p, Draw& d, TaskInfo& t, double& clock) {
  clock += p.rate > 0 ? d.exponential(p.rate) : 0.0;
  t.created = clock;
  t.payload = static_cast<float>(d.uniform(p.payload_min, p.payload_max));
  // P in (priority_min, 1]: 1 - u*(1 - min) with u in [0, 1) never reaches priority_min.
  t.priority = static_cast<float>(1.0 - d.rng.uniform() * (1.0 - p.priority_min));
  t.deadline = clock + d.uniform(p.deadline_min, p.deadline_max);
}

}  // namespace

std::vector<TaskInfo> generate_tasks(const TaskParams& p, const Stations& s, std::uint64_t seed) {
  Draw d{SplitMix64(seed ^ 0x7461736B73ull /* "tasks" */)};
  std::vector<TaskInfo> out;
  out.reserve(p.count);
  const double total = p.share_transport + p.share_pick + p.share_restock;
  double clock = 0;
  for (std::size_t i = 0; i < p.count; ++i) {
    TaskInfo t;
    t.id = static_cast<TaskId>(i);
    const double u = d.rng.uniform() * (total > 0 ? total : 1.0);
    if (u < p.share_pick) {
      t.type = TaskType::pick;  // shelf -> outbound
      t.pickup = d.pick_from(s.pick);
      t.drop = d.pick_from(s.drop);
    } else if (u < p.share_pick + p.share_restock) {
      t.type = TaskType::restock;  // inbound -> shelf
      t.pickup = d.pick_from(s.drop);
      t.drop = d.pick_from(s.pick);
    } else {
      t.type = TaskType::transport;  // shelf -> shelf
      t.pickup = d.pick_from(s.pick);
      t.drop = d.pick_from(s.pick);
    }
    fill_common(p, d, t, clock);
    out.push_back(t);
  }
  return out;
}

std::vector<TaskInfo> tasks_from_errands(const TaskParams& p, const std::vector<std::vector<CellIndex>>& errands,
                                         std::uint64_t seed) {
  Draw d{SplitMix64(seed ^ 0x6C6F7272ull /* "lorr" */)};
  std::vector<TaskInfo> out;
  const std::size_t n = std::min(p.count, errands.size());
  out.reserve(n);
  double clock = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (errands[i].empty()) continue;
    TaskInfo t;
    t.id = static_cast<TaskId>(out.size());
    t.type = TaskType::transport;
    t.pickup = errands[i].front();
    t.drop = errands[i].back();
    fill_common(p, d, t, clock);
    out.push_back(t);
  }
  return out;
}

TaskSource::TaskSource(World* world, const AuctionParams* auction, ActorRef dispatcher,
                       std::vector<TaskInfo> tasks, bool round_robin, std::size_t budget)
    : world_(world),
      auction_(auction),
      dispatcher_(dispatcher),
      tasks_(std::move(tasks)),
      round_robin_(round_robin),
      budget_(budget) {}

void TaskSource::on_start(Context& ctx) {
  if (!round_robin_) {
    schedule_next(ctx);
    return;
  }
  errand_of_.resize(world_->robot_count());
  for (RobotId r = 0; r < errand_of_.size(); ++r) {
    errand_of_[r] = r;
    reveal(ctx, r);
  }
}

void TaskSource::reveal(Context& ctx, RobotId robot) {
  if (tasks_.empty() || spawned_ >= budget_) return;
  TaskInfo t = tasks_[errand_of_[robot] % tasks_.size()];  // the file is cycled
  errand_of_[robot] += world_->robot_count();
  t.id = static_cast<TaskId>(spawned_++);
  t.created = static_cast<double>(ctx.now().count()) * 1e-9;
  t.deadline = t.created + 1e9;  // lifelong errands: no deadline that matters
  world_->add_task_record(t.id);
  ctx.spawn<Task>(world_, auction_, ActorRef{}, t, robot, ctx.self());
}

void TaskSource::on(Context& ctx, const TaskDone& d) {
  if (round_robin_ && d.robot < errand_of_.size()) reveal(ctx, d.robot);
}

void TaskSource::schedule_next(Context& ctx) {
  if (next_ >= tasks_.size()) return;  // all spawned; it stays to answer monitors (HeldBy)
  // Beyond any horizon (sim.duration is at most 1e9 s), and beyond what nanoseconds in 63
  // bits can hold: a very low rate's arrivals never come.
  if (!(tasks_[next_].created < 4e9)) return;
  const auto at = std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(tasks_[next_].created * 1e9)));
  ctx.schedule(std::max(at - ctx.now(), std::chrono::nanoseconds(1)), NextArrival{});
}

void TaskSource::on(Context& ctx, const NextArrival&) {
  // Every task due now (arrivals can coincide) is spawned in order.
  const double now = static_cast<double>(ctx.now().count()) * 1e-9;
  while (next_ < tasks_.size() && tasks_[next_].created <= now + 1e-9) {
    TaskInfo t = tasks_[next_++];
    t.created = now;
    ++spawned_;
    world_->add_task_record(t.id);
    ctx.spawn<Task>(world_, auction_, dispatcher_, t);
  }
  schedule_next(ctx);
}

void TaskSource::on(Context& ctx, const HeldBy& q) {
  AlsoHeld out;
  out.robot = q.robot;
  const auto known = std::span<const TaskId>(q.known, std::min(q.known_count, Heartbeat::max_tasks));
  // From the records as they were at the last tick boundary: the task actors may be writing
  // theirs now. A failed robot gets no new task meanwhile (it accepts none).
  for (const TaskId id : world_->held_at_last_tick(q.robot)) {
    const TaskRecord& t = world_->task_record(id);  // info and actor: written once, before
    if (!t.actor || std::find(known.begin(), known.end(), id) != known.end()) continue;
    const HeldTask h = world_->held_task(q.robot, id);
    if (out.count < Heartbeat::max_tasks) {
      out.tasks[out.count++] = h;
    } else {
      ctx.send(t.actor, GiveBack{id, q.robot});  // beyond what one answer carries: the auction
    }
  }
  world_->backbone_send(ctx, ctx.sender(), out);
}

}  // namespace hac::fleet
