#include "hac/fleet/world.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <list>
#include <mutex>
#include <unordered_map>

#include "hac/fleet/results_io.hpp"
#include "hac/planning/distance_field.hpp"

namespace hac::fleet {

std::string_view event_name(EventKind k) {
  switch (k) {
    case EventKind::task_created: return "task";
    case EventKind::announce: return "announce";
    case EventKind::award: return "award";
    case EventKind::decline: return "decline";
    case EventKind::delivered: return "delivered";
    case EventKind::expired: return "expired";
    case EventKind::charge: return "charge";
    case EventKind::crash: return "crash";
    case EventKind::lost: return "lost";
    case EventKind::flat: return "flat";
  }
  return "?";
}

/// Events appended by one thread between two commits.
struct World::EventBuffer {
  std::vector<WorldEvent> events;
};

namespace {

/// Per-thread cache of BFS distance fields (target -> distances), least recently used out,
/// bounded by memory rather than by a count of fields: on a large map with thousands of
/// robots each asking for the distance to its own pickup (the periodic energy checks), a
/// fixed count of 256 thrashed and made a 10,000-robot tick six times slower.
/// Exact distances: a cache hit or miss changes the speed, never the answer.
class FieldCache {
 public:
  /// The cached field of `target`, or null.
  const std::vector<std::uint32_t>* find(const mapping::GridMap& map, CellIndex target) {
    const auto it = index_.find(Key{&map, target});
    if (it == index_.end()) return nullptr;
    order_.splice(order_.begin(), order_, it->second);
    return &it->second->second;
  }
  const std::vector<std::uint32_t>& field(const mapping::GridMap& map, CellIndex target) {
    const Key key{&map, target};
    if (auto it = index_.find(key); it != index_.end()) {
      order_.splice(order_.begin(), order_, it->second);
      return it->second->second;
    }
    const std::size_t bytes = map.size() * sizeof(std::uint32_t);
    while (!order_.empty() && (bytes_ + bytes > max_bytes_ || index_.size() >= max_fields_)) {
      bytes_ -= order_.back().second.size() * sizeof(std::uint32_t);
      index_.erase(order_.back().first);
      order_.pop_back();
    }
    auto f = planning::distance_field(map, target);
    order_.emplace_front(key, f ? std::move(*f) : std::vector<std::uint32_t>(map.size(), planning::unreachable_distance));
    bytes_ += bytes;
    index_[key] = order_.begin();
    return order_.front().second;
  }

 private:
  struct Key {
    const mapping::GridMap* map;
    CellIndex target;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return std::hash<const void*>{}(k.map) ^ (std::size_t{k.target} * 0x9E3779B97F4A7C15ull);
    }
  };
  static constexpr std::size_t max_bytes_ = std::size_t{256} << 20;  ///< per thread
  static constexpr std::size_t max_fields_ = 65536;
  std::size_t bytes_ = 0;
  std::list<std::pair<Key, std::vector<std::uint32_t>>> order_;
  std::unordered_map<Key, decltype(order_)::iterator, KeyHash> index_;
};

std::atomic<std::uint64_t> next_world_id{1};

std::vector<std::uint32_t> multi_source_bfs(const mapping::GridMap& map, const std::vector<CellIndex>& sources,
                                            std::vector<CellIndex>& owner) {
  std::vector<std::uint32_t> dist(map.size(), planning::unreachable_distance);
  owner.assign(map.size(), mapping::invalid_cell);
  std::deque<CellIndex> q;
  for (CellIndex s : sources) {  // sources in index order: ties go to the lower charger
    if (!map.passable(s) || dist[s] == 0) continue;
    dist[s] = 0;
    owner[s] = s;
    q.push_back(s);
  }
  std::array<CellIndex, 4> nb{};
  while (!q.empty()) {
    const CellIndex c = q.front();
    q.pop_front();
    const std::size_t n = map.neighbours(c, nb);
    for (std::size_t i = 0; i < n; ++i) {
      if (dist[nb[i]] != planning::unreachable_distance) continue;
      dist[nb[i]] = dist[c] + 1;
      owner[nb[i]] = owner[c];
      q.push_back(nb[i]);
    }
  }
  return dist;
}

}  // namespace

/// What one thread caches for one world: BFS fields and planners (one GridPlanner per
/// thread). Keyed by the world's unique id, never by an address that a later world may
/// reuse; a thread that moves to another world starts afresh.
struct World::ThreadCache {
  std::uint64_t world = 0;
  FieldCache fields;
  std::unique_ptr<planning::GridPlanner> planners[2];
  World::EventBuffer* events = nullptr;
  std::vector<float> traffic;      // extra cost per cell (zero except `marked`)
  std::vector<CellIndex> marked;
};
namespace {
thread_local World::ThreadCache tl_cache;
}  // namespace

std::uint64_t World::tick_of(double seconds, double tick_seconds) {
  return static_cast<std::uint64_t>(std::llround(seconds / tick_seconds));
}

World::World(std::shared_ptr<const mapping::GridMap> map, const FleetConfig& cfg,
             std::vector<std::uint32_t> robot_class, std::vector<CellIndex> start)
    : id_(next_world_id.fetch_add(1, std::memory_order_relaxed)),
      map_(std::move(map)), cfg_(cfg), robot_class_(std::move(robot_class)) {
  // Up in the air every cell within the walls is open (shelves are below cruise height).
  auto air = std::make_shared<mapping::GridMap>(map_->rows(), map_->cols(), map_->name() + "/air");
  for (std::size_t i = 0; i < map_->size(); ++i)
    air->set_terrain(static_cast<CellIndex>(i), map_->terrain(static_cast<CellIndex>(i)) == mapping::Terrain::obstacle
                                                    ? mapping::Terrain::free
                                                    : map_->terrain(static_cast<CellIndex>(i)));
  air_map_ = std::move(air);

  double fastest = 0;
  for (const RobotClass& c : cfg_.classes) fastest = std::max(fastest, c.speed);
  if (fastest <= 0) fastest = 1;
  tick_seconds_ = 1.0 / fastest;
  for (const RobotClass& c : cfg_.classes)
    period_.push_back(std::max<std::uint32_t>(1, static_cast<std::uint32_t>(std::lround(fastest / std::max(c.speed, 1e-9)))));

  refs_.resize(robot_class_.size());
  pos_ = std::move(start);
  next_ = pos_;
  robot_records_.resize(robot_class_.size());
  for (RobotId r = 0; r < robot_class_.size(); ++r)
    robot_records_[r].battery = 1.0f;

  bucket_rows_ = (map_->rows() + bucket_size_ - 1) / bucket_size_;
  bucket_cols_ = (map_->cols() + bucket_size_ - 1) / bucket_size_;
  buckets_.assign(static_cast<std::size_t>(bucket_rows_ * bucket_cols_), {});
  rebuild_radio();

  auto chargers = map_->cells_of(mapping::Terrain::charger);
  if (chargers.empty()) chargers = map_->cells_of(mapping::Terrain::drop);  // LoRR maps: service cells
  chargers_ = chargers;
  charger_dist_[0] = multi_source_bfs(*map_, chargers, charger_of_[0]);
  charger_dist_[1] = multi_source_bfs(*air_map_, chargers, charger_of_[1]);
  for (auto& t : charger_taker_) t.assign(map_->size(), no_robot);
  stamp_.assign(map_->size(), 0);
  // Up to 64 M task records (16,384 chunks of 4,096), allocated chunk by chunk as needed.
  task_chunks_.resize(16384);
  task_chunk_ptrs_ = std::vector<std::atomic<TaskRecord*>>(16384);
  cells_.resize(map_->size());
  air_cells_.resize(map_->size());
  zone_size_ = std::max<std::uint32_t>(4, cfg_.reservation.zone_size);
  zone_rows_ = (static_cast<std::uint32_t>(map_->rows()) + zone_size_ - 1) / zone_size_;
  zone_cols_ = (static_cast<std::uint32_t>(map_->cols()) + zone_size_ - 1) / zone_size_;
  edges_.resize(zone_rows_ * zone_cols_);
  failure_records_.resize(robot_class_.size());
  home_zone_.resize(robot_class_.size());
  for (RobotId r = 0; r < robot_class_.size(); ++r) home_zone_[r] = zone_of(pos_[r]);
}

World::~World() { close_trace(); }

TaskRecord& World::task_record(TaskId t) {
  // acquire: pairs with add_task_record's release; the chunk is constructed.
  return task_chunk_ptrs_[t / task_chunk].load(std::memory_order_acquire)[t % task_chunk];
}
const TaskRecord& World::task_record(TaskId t) const {
  return task_chunk_ptrs_[t / task_chunk].load(std::memory_order_acquire)[t % task_chunk];
}

TaskRecord& World::add_task_record(TaskId t) {
  const std::size_t chunk = t / task_chunk;
  if (chunk >= task_chunk_ptrs_.size()) {
    spdlog::critical("fleet: more than {} tasks", task_chunk_ptrs_.size() * task_chunk);
    std::abort();
  }
  if (task_chunk_ptrs_[chunk].load(std::memory_order_relaxed) == nullptr) {
    task_chunks_[chunk] = std::make_unique<TaskRecord[]>(task_chunk);
    task_chunk_ptrs_[chunk].store(task_chunks_[chunk].get(), std::memory_order_release);
  }
  task_count_.store(std::max<std::size_t>(task_count_.load(std::memory_order_relaxed), t + 1), std::memory_order_release);
  return task_record(t);
}

void World::rebuild_radio() {
  for (auto& b : buckets_) b.clear();
  occupancy_.assign(map_->size(), 0);
  air_occupancy_.assign(map_->size(), 0);
  for (RobotId r = 0; r < pos_.size(); ++r) {
    (aerial(r) ? air_occupancy_ : occupancy_)[pos_[r]] = r + 1;
    const mapping::Cell c = map_->cell(pos_[r]);
    buckets_[static_cast<std::size_t>((c.row / bucket_size_) * bucket_cols_ + c.col / bucket_size_)].push_back(r);
  }
}

void World::robots_within(CellIndex center, double radius, std::vector<RobotId>& out) const {
  out.clear();
  if (radius < 0) return;
  const mapping::Cell c = map_->cell(center);
  const auto reach = static_cast<std::int32_t>(std::ceil(radius));
  const std::int32_t br0 = std::max(0, (c.row - reach) / bucket_size_);
  const std::int32_t br1 = std::min(bucket_rows_ - 1, (c.row + reach) / bucket_size_);
  const std::int32_t bc0 = std::max(0, (c.col - reach) / bucket_size_);
  const std::int32_t bc1 = std::min(bucket_cols_ - 1, (c.col + reach) / bucket_size_);
  const double r2 = radius * radius;
  for (std::int32_t br = br0; br <= br1; ++br)
    for (std::int32_t bc = bc0; bc <= bc1; ++bc)
      for (RobotId r : buckets_[static_cast<std::size_t>(br * bucket_cols_ + bc)]) {
        const mapping::Cell p = map_->cell(pos_[r]);
        const double dr = p.row - c.row, dc = p.col - c.col;
        if (dr * dr + dc * dc <= r2) out.push_back(r);
      }
  std::sort(out.begin(), out.end());
}

std::uint32_t World::count_within(CellIndex center, double radius) const {
  thread_local std::vector<RobotId> scratch;
  robots_within(center, radius, scratch);
  return static_cast<std::uint32_t>(scratch.size());
}

World::ThreadCache& World::cache() const {
  if (tl_cache.world != id_) {
    tl_cache.fields = FieldCache{};
    tl_cache.planners[0].reset();
    tl_cache.planners[1].reset();
    tl_cache.events = nullptr;
    tl_cache.traffic.clear();
    tl_cache.marked.clear();
    tl_cache.world = id_;
  }
  return tl_cache;
}

std::uint32_t World::distance(CellIndex from, CellIndex to, bool aerial) const {
  const mapping::GridMap& m = aerial ? *air_map_ : *map_;
  if (from == to) return 0;
  return cache().fields.field(m, to)[from];
}

std::uint32_t World::distance_once(CellIndex from, CellIndex to, bool aerial) const {
  const auto& m = aerial ? air_map_ : map_;
  if (from == to) return 0;
  ThreadCache& tc = cache();
  if (const auto* f = tc.fields.find(*m, to)) return (*f)[from];
  auto& slot = tc.planners[aerial ? 1 : 0];
  if (!slot) slot = std::make_unique<planning::GridPlanner>(m);
  // Unit move costs: A*'s shortest path has the length a field would give.
  const auto d = slot->distance(from, to);
  if (d) return *d;
  if (d.error() == planning::PlanError::unreachable) return planning::unreachable_distance;
  return tc.fields.field(*m, to)[from];  // anything else (not expected): the field decides
}

std::uint32_t World::charger_distance(CellIndex cell, bool aerial) const {
  return chargers_.empty() ? 0 : charger_dist_[aerial ? 1 : 0][cell];
}
CellIndex World::nearest_charger(CellIndex cell, bool aerial) const { return charger_of_[aerial ? 1 : 0][cell]; }

CellIndex World::free_charger(CellIndex cell, bool aerial, CellIndex except, std::size_t candidates,
                              std::uint32_t crowd_limit, double crowd_radius, RobotId self) const {
  if (chargers_.empty()) return mapping::invalid_cell;
  thread_local std::vector<std::pair<std::int32_t, CellIndex>> near;
  near.clear();
  for (CellIndex c : chargers_)
    if (c != except) near.emplace_back(map_->manhattan(cell, c), c);
  if (near.empty()) return nearest_charger(cell, aerial);
  std::sort(near.begin(), near.end());
  const std::size_t k = std::min(candidates, near.size());
  // First a charger nobody else is going to: robots that chose one charger together queued
  // at it, and went on from one taken charger to the next through the crowd along the edge.
  for (const bool honour_bookings : {true, false}) {
    const auto free_and_reachable = [&](CellIndex c) {
      return !occupied(c, aerial) && !(honour_bookings && booked_by_other(c, aerial, self)) &&
             distance(cell, c, aerial) != planning::unreachable_distance;
    };
    // Past a crowd (a jam along an edge): robots on their way to charge in one ran flat there.
    // Bookings are passed only among the k nearest: at 20 tasks per second, robots whose near
    // chargers were all booked went for free ones across the map and ran flat on the way.
    const std::size_t scope = honour_bookings ? k : near.size();
    if (crowd_limit > 0)
      for (std::size_t i = 0; i < scope; ++i) {
        const CellIndex c = near[i].second;
        if (!crowded(c, crowd_limit, crowd_radius) && free_and_reachable(c)) return c;
      }
    for (std::size_t i = 0; i < k; ++i)
      if (free_and_reachable(near[i].second)) return near[i].second;
  }
  return near.front().second;
}

planning::GridPath World::plan(CellIndex from, CellIndex to, bool aerial, std::span<const CellIndex> avoid,
                               bool around_traffic) const {
  const auto& m = aerial ? air_map_ : map_;
  ThreadCache& tc = cache();
  auto& slot = tc.planners[aerial ? 1 : 0];
  if (!slot) slot = std::make_unique<planning::GridPlanner>(m);
  planning::PlanOptions options;
  options.blocked = avoid;
  // Around traffic: the robots the planning robot senses near it (as of the last tick)
  // make their cells dearer, so that it takes the other lane rather than queue.
  std::vector<CellIndex>& marked = tc.marked;
  if (around_traffic) {
    tc.traffic.resize(m->size(), 0.0f);
    const mapping::Cell c = m->cell(from);
    constexpr std::int32_t radius = 8;
    constexpr float cost = 4.0f;
    for (std::int32_t dr = -radius; dr <= radius; ++dr)
      for (std::int32_t dc = -radius + std::abs(dr); dc <= radius - std::abs(dr); ++dc) {
        const mapping::Cell n{c.row + dr, c.col + dc};
        if (!m->in_bounds(n)) continue;
        const CellIndex i = m->index(n);
        if (i != from && i != to && occupied(i, aerial)) {
          tc.traffic[i] = cost;
          marked.push_back(i);
        }
      }
    options.extra_cost = tc.traffic;
  }
  auto p = slot->plan(from, to, options);
  for (CellIndex i : marked) tc.traffic[i] = 0.0f;
  marked.clear();
  return p ? std::move(*p) : planning::GridPath{};
}

planning::GridPath World::plan_preferring(CellIndex from, CellIndex to, bool aerial,
                                          std::span<const CellIndex> keep,
                                          std::span<const CellIndex> prefer,
                                          bool around_traffic) const {
  thread_local std::vector<CellIndex> both;
  both.assign(keep.begin(), keep.end());
  both.insert(both.end(), prefer.begin(), prefer.end());
  planning::GridPath path = plan(from, to, aerial, both, around_traffic);
  if (path.empty() && !keep.empty() && !prefer.empty())
    path = plan(from, to, aerial, keep, around_traffic);
  if (path.empty() && !both.empty()) path = plan(from, to, aerial, {});
  return path;
}

std::uint32_t World::zone_of(CellIndex c) const {
  const mapping::Cell rc = map_->cell(c);
  return static_cast<std::uint32_t>(rc.row) / zone_size_ * zone_cols_ + static_cast<std::uint32_t>(rc.col) / zone_size_;
}

CellIndex World::zone_center(std::uint32_t zone) const {
  const std::int32_t zr = static_cast<std::int32_t>(zone / zone_cols_), zc = static_cast<std::int32_t>(zone % zone_cols_);
  const std::int32_t z = static_cast<std::int32_t>(zone_size_);
  const std::int32_t row = std::min(map_->rows() - 1, zr * z + z / 2), col = std::min(map_->cols() - 1, zc * z + z / 2);
  return map_->index({row, col});
}

double World::cell_distance(CellIndex a, CellIndex b) const {
  const mapping::Cell p = map_->cell(a), q = map_->cell(b);
  const double dr = p.row - q.row, dc = p.col - q.col;
  return std::sqrt(dr * dr + dc * dc);
}

World::EventBuffer& World::local_events() {
  auto& slot = cache().events;
  if (!slot) {
    std::lock_guard lock(event_buffers_mutex_);
    event_buffers_.push_back(std::make_unique<EventBuffer>());
    slot = event_buffers_.back().get();
  }
  return *slot;
}

void World::record(const WorldEvent& e) { local_events().events.push_back(e); }

bool World::open_trace(const std::string& path) {
  trace_ = std::make_unique<std::ofstream>(path, std::ios::binary | std::ios::trunc);
  if (!*trace_) {
    trace_.reset();
    return false;
  }
  // The first line describes the run, so a reader can replay it on the right map.
  *trace_ << "{\"format\":\"hacfrl-trace\",\"version\":1,\"map\":" << json_string(map_->name())
          << ",\"rows\":" << map_->rows() << ",\"cols\":" << map_->cols()
          << ",\"robots\":" << pos_.size() << ",\"tick_seconds\":" << tick_seconds_
          << ",\"aerial\":[";
  for (RobotId r = 0; r < pos_.size(); ++r) *trace_ << (r ? "," : "") << (aerial(r) ? 1 : 0);
  *trace_ << "]}\n";
  return true;
}

bool World::close_trace() {
  if (!trace_) return true;
  flush_events();
  trace_->flush();
  const bool ok = trace_->good();  // a failed write (disk full) leaves the stream failed
  trace_.reset();
  return ok;
}

void World::flush_events() {
  std::vector<WorldEvent> all;
  for (auto& b : event_buffers_) {
    all.insert(all.end(), b->events.begin(), b->events.end());
    b->events.clear();
  }
  if (!trace_) return;
  // A total order that does not depend on which worker recorded what.
  std::sort(all.begin(), all.end(), [](const WorldEvent& x, const WorldEvent& y) {
    if (x.time != y.time) return x.time < y.time;
    if (x.kind != y.kind) return x.kind < y.kind;
    if (x.a != y.a) return x.a < y.a;
    if (x.b != y.b) return x.b < y.b;
    return x.order < y.order;
  });
  char buf[160];
  for (const WorldEvent& e : all) {
    const int n = std::snprintf(buf, sizeof buf, "{\"t\":%.6f,\"ev\":\"%s\",\"a\":%u,\"b\":%u,\"v\":%.6g}\n", e.time,
                                event_name(static_cast<EventKind>(e.kind)).data(), e.a, e.b, e.value);
    trace_->write(buf, n);
  }
}

World::Counters World::local_counters() const {
  auto v = [](const std::atomic<std::uint64_t>& a) { return a.load(std::memory_order_relaxed); };
  return {v(created_),  v(completed_), v(expired_),       v(reservations_),   v(probes_),
          v(livelocks_), v(make_way_), v(deadlocks_),      v(by_yield_),       v(by_edge_),
          v(reallocations_), v(radio_messages_), v(radio_lost_), v(radio_relayed_), v(radio_bytes_)};
}

void World::rebuild_charger_bookings() {
  const auto books = [&](RobotId r) -> CellIndex {
    const RobotRecord& rr = robot_records_[r];
    const bool live =
        rr.activity == RobotActivity::moving || rr.activity == RobotActivity::charging;
    return live && !robot_lost(r) ? rr.charger : mapping::invalid_cell;
  };
  // A booking stays with its robot while it keeps it; a free charger goes to the lowest id
  // that books it (two robots may choose one charger in the same tick).
  for (CellIndex c : chargers_)
    for (auto& takers : charger_taker_) {
      RobotId& t = takers[c];
      if (t != no_robot && books(t) != c) t = no_robot;
    }
  for (RobotId r = 0; r < robot_records_.size(); ++r) {
    const CellIndex c = books(r);
    // (A record from another process of a split run is not trusted to name a cell.)
    if (c == mapping::invalid_cell || c >= map_->size()) continue;
    RobotId& t = charger_taker_[aerial(r) ? 1 : 0][c];
    if (t == no_robot) t = r;
  }
}

void World::commit_tick(std::uint64_t k) {
  tick_ = k;
  // The validator: after this tick's moves, no two bodies of one layer share a cell (vertex
  // conflict), and no two swapped cells (edge conflict). It reads bodies only, not what the
  // robots believe.
  std::uint64_t vertex = 0, edge = 0;
  for (int layer = 0; layer < 2; ++layer) {
    if (++stamp_gen_ == 0) {
      std::fill(stamp_.begin(), stamp_.end(), 0);
      stamp_gen_ = 1;
    }
    const std::uint32_t gen = stamp_gen_;
    thread_local std::vector<std::uint32_t> occupant;
    occupant.resize(map_->size());
    for (RobotId r = 0; r < next_.size(); ++r) {
      if (aerial(r) != (layer == 1)) continue;
      const CellIndex c = next_[r];
      if (stamp_[c] == gen) {
        ++vertex;
      } else {
        stamp_[c] = gen;
        occupant[c] = r;
      }
    }
    for (RobotId r = 0; r < next_.size(); ++r) {
      if (aerial(r) != (layer == 1) || next_[r] == pos_[r]) continue;
      // r moved from a to b; a swap is someone who moved from b to a.
      const CellIndex a = pos_[r], b = next_[r];
      if (stamp_[a] == gen) {
        const RobotId o = occupant[a];
        if (o != r && pos_[o] == b && next_[o] == a && r < o) ++edge;
      }
    }
  }
  vertex_conflicts_ += vertex;
  edge_conflicts_ += edge;
  pos_ = next_;
  rebuild_radio();
  rebuild_charger_bookings();

  TickSample s;
  s.tick = k;
  s.time = static_cast<double>(k) * tick_seconds_;
  double battery = 0;
  for (const RobotRecord& rr : robot_records_) {
    switch (rr.activity) {
      case RobotActivity::moving: ++s.moving; break;
      case RobotActivity::idle: ++s.idle; break;
      case RobotActivity::charging: ++s.charging; break;
      default: break;
    }
    battery += rr.battery;
  }
  s.battery_mean = robot_records_.empty() ? 0 : battery / static_cast<double>(robot_records_.size());
  s.completed = tasks_completed();
  s.open_tasks = tasks_created() - s.completed - tasks_expired();
  s.vertex_conflicts = vertex;
  s.edge_conflicts = edge;
  series_.push_back(s);

  if (trace_) {
    flush_events();
    std::string line;
    line.reserve(16 + pos_.size() * 7);
    line += "{\"tick\":";
    line += std::to_string(k);
    line += ",\"pos\":[";
    for (RobotId r = 0; r < pos_.size(); ++r) {
      if (r) line += ',';
      line += std::to_string(pos_[r]);
    }
    line += "]}\n";
    trace_->write(line.data(), static_cast<std::streamsize>(line.size()));
  } else {
    for (auto& b : event_buffers_) b->events.clear();
  }
}

double World::monitor_window() const {
  const FaultParams& f = config().faults;
  const NetworkParams& n = config().network;
  double w = f.heartbeat_window;
  if (n.enabled) {
    w += n.latency_max;  // the last beat may be on its way
    if (f.adaptive_window && n.loss > 0) {
      // Enough beats that all of them being lost (a false alarm) has odds below 1e-6.
      // A beat beyond R_c takes two hops, and is lost if either is.
      const double loss = n.range > 0 ? 1 - (1 - n.loss) * (1 - n.loss) : n.loss;
      const double beats = World::tries_for_rare_failure(loss);
      w = std::max(w, beats * f.heartbeat_period + n.latency_max);
    }
  }
  return w;
}

double World::halt_after() const {
  return monitor_window() - (radio_on() ? config().network.latency_max : 0.0) - 2 * tick_seconds();
}

void World::update_held() {
  held_.resize(robot_records_.size());
  for (auto& v : held_) v.clear();
  for (TaskId id = 0; id < task_count(); ++id) {
    const TaskRecord& t = task_record(id);
    if (t.state == TaskRecord::State::awarded && t.robot < held_.size()) held_[t.robot].push_back(id);
  }
}

const std::vector<TaskId>& World::held_at_last_tick(RobotId r) const {
  static const std::vector<TaskId> none;
  return r < held_.size() ? held_[r] : none;
}

}  // namespace hac::fleet
