#include "hac/fleet/simulation.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <numeric>
#include <type_traits>

#include "hac/fleet/assignment.hpp"
#include "hac/fleet/cell.hpp"
#include "hac/fleet/config_io.hpp"
#include "hac/fleet/dispatcher.hpp"
#include "hac/fleet/edge_server.hpp"
#include "hac/fleet/results_io.hpp"
#include "hac/fleet/robot.hpp"
#include "hac/fleet/task_source.hpp"
#include "hac/fleet/world.hpp"
#include "hac/mapping/lorr.hpp"
#include "hac/mapping/movingai.hpp"
#include "hac/mapping/warehouse_generator.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

namespace {

/// Logical ids that do not depend on spawn order or process layout.
constexpr std::uint64_t robot_logical(RobotId r) { return detail::mix64(0x524F424F54ull ^ (std::uint64_t{r} << 8)); }
constexpr std::uint64_t cell_logical(CellIndex c) { return detail::mix64(0x43454C4Cull ^ (std::uint64_t{c} << 8)); }
constexpr std::uint64_t singleton_logical(std::uint64_t tag) { return detail::mix64(0x53494E47ull ^ (tag << 8)); }

struct Loaded {
  std::shared_ptr<mapping::GridMap> map;
  std::vector<CellIndex> starts;                 // LoRR agent starts
  std::vector<std::vector<CellIndex>> errands;   // LoRR tasks
  std::vector<InputFile> inputs;                 // the files a LoRR json named
};

void add_instance_files(Loaded& out, const std::string& key, const mapping::LorrInstance& inst) {
  out.inputs.emplace_back(key + "'s mapFile", inst.map_file);
  out.inputs.emplace_back(key + "'s agentFile", inst.agent_file);
  out.inputs.emplace_back(key + "'s taskFile", inst.task_file);
}

std::expected<Loaded, std::string> load_map(const FleetConfig& cfg) {
  Loaded out;
  switch (cfg.map.kind) {
    case MapSource::Kind::generated: {
      auto m = mapping::generate_warehouse(cfg.map.warehouse);
      if (!m) return std::unexpected("map.warehouse." + m.error().message());
      out.map = std::make_shared<mapping::GridMap>(std::move(*m));
      break;
    }
    case MapSource::Kind::movingai: {
      auto m = mapping::load_movingai_map(cfg.map.path);
      if (!m) return std::unexpected(m.error().message());
      out.map = std::make_shared<mapping::GridMap>(std::move(*m));
      break;
    }
    case MapSource::Kind::lorr: {
      auto inst = mapping::load_lorr_instance(cfg.map.path);
      if (!inst) return std::unexpected(inst.error().message());
      add_instance_files(out, "map.path", *inst);
      out.map = std::make_shared<mapping::GridMap>(std::move(inst->map));
      out.starts = std::move(inst->agent_starts);
      out.errands = std::move(inst->tasks);
      if (out.errands.empty())
        return std::unexpected(cfg.map.path + ": the instance's tasks file lists no tasks");
      break;
    }
  }
  if (!cfg.tasks.file.empty() && cfg.map.kind != MapSource::Kind::lorr) {
    auto inst = mapping::load_lorr_instance(cfg.tasks.file);
    if (!inst) return std::unexpected(inst.error().message());
    add_instance_files(out, "tasks.file", *inst);
    if (inst->map.rows() != out.map->rows() || inst->map.cols() != out.map->cols())
      return std::unexpected(cfg.tasks.file + ": task file's map is " + std::to_string(inst->map.rows()) + "x" +
                             std::to_string(inst->map.cols()) + ", the run's map " + std::to_string(out.map->rows()) +
                             "x" + std::to_string(out.map->cols()));
    if (inst->tasks.empty())
      return std::unexpected(cfg.tasks.file + ": the instance's tasks file lists no tasks");
    // Its locations were checked against its own map; they must be open on the run's too.
    for (std::size_t t = 0; t < inst->tasks.size(); ++t)
      for (std::size_t e = 0; e < inst->tasks[t].size(); ++e)
        if (!out.map->passable(inst->tasks[t][e])) {
          const mapping::Cell c = out.map->cell(inst->tasks[t][e]);
          return std::unexpected(
              cfg.tasks.file + ": task " + std::to_string(t) + ", errand " + std::to_string(e) +
              ": location " + std::to_string(inst->tasks[t][e]) + " (row " + std::to_string(c.row) +
              ", col " + std::to_string(c.col) + ") is an obstacle of the run's map");
        }
    out.errands = std::move(inst->tasks);
  }
  return out;
}

/// Class of each robot: largest-remainder apportionment of the shares, then shuffled.
std::vector<std::uint32_t> assign_classes(const FleetConfig& cfg, SplitMix64& rng) {
  const std::size_t n = cfg.robots;
  double total = 0;
  for (const RobotClass& c : cfg.classes) total += std::max(0.0, c.share);
  std::vector<std::uint32_t> out;
  std::vector<std::pair<double, std::uint32_t>> remainders;
  for (std::uint32_t k = 0; k < cfg.classes.size(); ++k) {
    const double exact = total > 0 ? static_cast<double>(n) * std::max(0.0, cfg.classes[k].share) / total : 0;
    const auto whole = static_cast<std::size_t>(std::floor(exact));
    out.insert(out.end(), whole, k);
    remainders.emplace_back(exact - static_cast<double>(whole), k);
  }
  std::stable_sort(remainders.begin(), remainders.end(), [](auto& a, auto& b) { return a.first > b.first; });
  for (std::size_t i = 0; out.size() < n; ++i) out.push_back(remainders[i % remainders.size()].second);
  for (std::size_t i = out.size(); i > 1; --i) std::swap(out[i - 1], out[rng.below(i)]);
  return out;
}

/// Distinct start cells, avoiding stations and chargers where possible.
std::vector<CellIndex> place_robots(const mapping::GridMap& map, std::size_t n, SplitMix64& rng) {
  std::vector<CellIndex> plain, special;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const auto c = static_cast<CellIndex>(i);
    if (!map.passable(c)) continue;
    (map.terrain(c) == mapping::Terrain::free ? plain : special).push_back(c);
  }
  for (std::size_t i = plain.size(); i > 1; --i) std::swap(plain[i - 1], plain[rng.below(i)]);
  for (std::size_t i = special.size(); i > 1; --i) std::swap(special[i - 1], special[rng.below(i)]);
  plain.insert(plain.end(), special.begin(), special.end());
  plain.resize(std::min(n, plain.size()));
  return plain;
}

Distribution summarise(std::vector<double> v) {
  Distribution d;
  d.count = v.size();
  if (v.empty()) return d;
  std::sort(v.begin(), v.end());
  d.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))]; };
  d.p50 = q(0.5);
  d.p95 = q(0.95);
  d.max = v.back();
  return d;
}

/// Auction cost over optimal cost on the same snapshots. A snapshot is the set of tasks
/// awarded in one window of `window` seconds, with the bids each received in its final
/// round. A robot that wins several of them in the window really pays the queue term for
/// each earlier one (its bids were made before it knew), so its j-th win (j = 0, 1, ...)
/// costs its bid plus lambda2 * j. The optimum solves the same costs exactly: one
/// row per (robot, j) with cost bid + lambda2 * j, each used at most once (LEMON). So
/// optimal <= auction, and the ratio measures what greedy, per-task awarding loses.
void compare_with_optimal(const World& world, double window, double lambda2, Results& r) {
  std::map<std::int64_t, std::vector<const TaskRecord*>> windows;
  for (TaskId id = 0; id < world.task_count(); ++id) {
    const TaskRecord& t = world.task_record(id);
    if (t.awarded >= 0 && !t.final_bids.empty() && t.robot != no_robot)
      windows[static_cast<std::int64_t>(std::floor(t.awarded / window))].push_back(&t);
  }
  double ratio_sum = 0;
  std::uint64_t snapshots = 0;
  for (auto& [w, group] : windows) {
    if (group.size() < 2) continue;  // one task: trivially optimal, not informative
    std::sort(group.begin(), group.end(), [](const TaskRecord* x, const TaskRecord* y) {
      return x->awarded != y->awarded ? x->awarded < y->awarded : x->info.id < y->info.id;
    });
    std::map<RobotId, std::size_t> robot_index;
    for (const TaskRecord* t : group)
      for (auto [robot, cost] : t->final_bids) robot_index.emplace(robot, 0);
    std::size_t k = 0;
    for (auto& [robot, idx] : robot_index) idx = k++;
    const std::size_t copies = group.size();
    CostMatrix m(robot_index.size() * copies, group.size());
    double auction = 0;
    std::map<RobotId, std::size_t> wins;
    for (std::size_t j = 0; j < group.size(); ++j) {
      for (auto [robot, cost] : group[j]->final_bids)
        for (std::size_t c = 0; c < copies; ++c)
          m.set(robot_index[robot] * copies + c, j, cost + lambda2 * static_cast<double>(c));
      auction += group[j]->winning_bid + lambda2 * static_cast<double>(wins[group[j]->robot]++);
    }
    auto opt = optimal_assignment(m);
    if (!opt || opt->assigned != group.size()) continue;
    // Bids may be negative (the priority term); compare costs shifted to be positive.
    const double shift = static_cast<double>(group.size());
    const double o = opt->total_cost + shift;
    if (o <= 0) continue;
    ratio_sum += (auction + shift) / o;
    ++snapshots;
  }
  r.optimality_snapshots = snapshots;
  r.auction_over_optimal = snapshots ? ratio_sum / static_cast<double>(snapshots) : 0;
}


/// Plain values appended to bytes, and read back with bounds checks: what the processes of
/// a split fleet tell each other.
class Packer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* b = reinterpret_cast<const std::byte*>(&v);
    buf_.insert(buf_.end(), b, b + sizeof(T));
  }
  /// A count, then (robot, value(robot)) for each of `robots`.
  template <class F>
  void put_robots(const std::vector<RobotId>& robots, F&& value) {
    put(static_cast<std::uint32_t>(robots.size()));
    for (RobotId r : robots) {
      put(r);
      put(value(r));
    }
  }
  void put_string(const std::string& v) {
    put(static_cast<std::uint32_t>(v.size()));
    const auto* b = reinterpret_cast<const std::byte*>(v.data());
    buf_.insert(buf_.end(), b, b + v.size());
  }
  std::vector<std::byte>& bytes() { return buf_; }

 private:
  std::vector<std::byte> buf_;
};

class Unpacker {
 public:
  explicit Unpacker(std::span<const std::byte> b) : b_(b) {}
  template <class T>
  bool get(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (b_.size() - at_ < sizeof(T)) return false;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return true;
  }
  /// Reads what Packer::put_robots wrote, values of type T: each entry that `accept(robot,
  /// value)` goes to `apply(robot, value)`; false at the first malformed or refused one.
  template <class T, class Accept, class Apply>
  bool get_robots(Accept&& accept, Apply&& apply) {
    std::uint32_t n = 0;
    if (!get(n)) return false;
    for (std::uint32_t i = 0; i < n; ++i) {
      RobotId r = 0;
      T v{};
      if (!get(r) || !get(v) || !accept(r, v)) return false;
      apply(r, v);
    }
    return true;
  }
  bool get_string(std::string& v) {
    std::uint32_t n = 0;
    if (!get(n) || b_.size() - at_ < n) return false;
    v.assign(reinterpret_cast<const char*>(b_.data() + at_), n);
    at_ += n;
    return true;
  }
  bool done() const { return at_ == b_.size(); }

 private:
  std::span<const std::byte> b_;
  std::size_t at_ = 0;
};

/// This process's share of a fleet split over a process group: zones in contiguous
/// blocks over the zone members (zone z belongs to member z * zone_members / zones), each
/// embedded robot on its own member after them, the task source and dispatcher to member 0.
/// Messages between members are split into pieces a control message can carry.
struct Split {
  ProcessGroup* group = nullptr;  // null: one process runs everything
  std::uint32_t zones = 1;
  const World* world = nullptr;
  std::vector<std::int32_t> robot_member;  // embedded robots: their member; -1 = by zone
  std::vector<std::uint32_t> zone_owner;   // now: a lost member's zones go to the others
  std::vector<std::uint32_t> first_owner;  // at the start: where each zone's robots run
  std::vector<bool> lost;                  // per member: its process ended (ProcessGroup::losses)

  /// Sets the owners (after robot_member).
  void init() {
    zone_owner.resize(zones);
    for (std::uint32_t z = 0; z < zones; ++z)
      zone_owner[z] = static_cast<std::uint32_t>(std::uint64_t{z} * zone_members() / zones);
    first_owner = zone_owner;
    lost.assign(procs(), false);
  }

  std::uint32_t me() const { return group ? group->index() : 0; }
  std::uint32_t procs() const { return group ? group->size() : 1; }
  std::uint32_t zone_members() const {
    std::uint32_t embedded = 0;
    for (std::int32_t m : robot_member) embedded += m >= 0 ? 1 : 0;
    return procs() - embedded;
  }
  std::uint32_t owner(std::uint32_t zone) const { return zone_owner[zone]; }
  bool mine(std::uint32_t zone) const { return owner(zone) == me(); }
  /// The member that runs robot r (its home zone's, unless it is embedded).
  std::uint32_t robot_owner(RobotId r) const {
    return r < robot_member.size() && robot_member[r] >= 0 ? static_cast<std::uint32_t>(robot_member[r])
                                                            : first_owner[world->home_zone(r)];
  }
  bool leader() const { return me() == 0; }

  /// Sends `bytes` to every other member, then hands each one's message (in member order) to
  /// `read(member, unpacker)`: an error if the group broke, or if `read` refuses a message or
  /// leaves part of it unread ("member q " + `what`). A lost member sends nothing.
  template <class Read>
  std::expected<void, std::string> exchange(std::span<const std::byte> bytes, const std::string& what, Read&& read) const {
    auto got = group->exchange(bytes);
    if (!got) return std::unexpected(group->error());
    for (std::uint32_t q = 0; q < procs(); ++q) {
      if (q == me() || !(*got)[q]) continue;
      Unpacker u(*(*got)[q]);
      if (!read(q, u) || !u.done()) return std::unexpected("member " + std::to_string(q) + " " + what);
    }
    return {};
  }
};

/// The first key whose value differs between two configurations written by
/// dump_config_yaml: {dotted key (robot_classes[1].speed), value in `a`, value in `b`}.
std::array<std::string, 3> first_difference(const std::string& a, const std::string& b) {
  auto lines = [](const std::string& text) {
    std::vector<std::string> out;
    std::size_t from = 0;
    while (from <= text.size()) {
      const std::size_t to = std::min(text.find('\n', from), text.size());
      std::string l = text.substr(from, to - from);
      if (const auto hash = l.find(" #"); hash != std::string::npos)
        l.resize(hash);  // the key's comment
      while (!l.empty() && l.back() == ' ') l.pop_back();
      out.push_back(std::move(l));
      from = to + 1;
    }
    return out;
  };
  const std::vector<std::string> la = lines(a), lb = lines(b);
  struct Level {
    std::size_t indent;
    std::string name;
    std::size_t items = 0;
  };
  std::vector<Level> path;  // the keys (and list items) enclosing the current line
  auto enter = [&path](std::size_t indent, std::string name) {
    while (!path.empty() && path.back().indent >= indent) path.pop_back();
    path.push_back({indent, std::move(name)});
  };
  auto value = [](const std::vector<std::string>& l, std::size_t i) {
    if (i >= l.size() || l[i].empty()) return std::string("(nothing)");
    const std::size_t colon = l[i].find(": ");
    return "'" + (colon == std::string::npos ? l[i] : l[i].substr(colon + 2)) + "'";
  };
  for (std::size_t i = 0; i < std::max(la.size(), lb.size()); ++i) {
    const std::string& l = i < la.size() ? la[i] : lb[i];
    std::size_t indent = l.find_first_not_of(' ');
    if (indent == std::string::npos) continue;
    std::string rest = l.substr(indent);
    if (rest.rfind("- ", 0) == 0) {  // a list item: its index under the enclosing key
      while (!path.empty() && path.back().indent >= indent) path.pop_back();
      const std::size_t index = path.empty() ? 0 : path.back().items++;
      path.push_back({indent, "[" + std::to_string(index) + "]"});
      rest = rest.substr(2);
      indent += 2;
    }
    enter(indent, rest.substr(0, rest.find(':')));
    if (i < la.size() && i < lb.size() && la[i] == lb[i]) continue;
    std::string key;
    for (const Level& lv : path)
      key += (key.empty() || lv.name.front() == '[' ? "" : ".") + lv.name;
    return {key, value(la, i), value(lb, i)};
  }
  return {"(nothing)", "", ""};
}

/// What the members of a split run must agree on, as one member sees it, and an error if
/// it cannot take part: then every member fails with that error, instead of the others
/// going on without it (a member that ends is otherwise a lost robot host, Phase 3).
struct Agreement {
  std::string config;       ///< as YAML, less what may differ between members (outputs, threads)
  std::uint64_t world = 0;  ///< map cells, robot classes and starts, the bid adjustment
  std::vector<RobotId> embedded;
  std::string error;

  Agreement(const FleetConfig& cfg, const mapping::GridMap& map,
            const std::vector<std::uint32_t>& classes, const std::vector<CellIndex>& starts,
            const RunHooks& hooks, std::string why)
      : embedded(hooks.embedded), error(std::move(why)) {
    FleetConfig c = cfg;
    c.output.clear();
    c.trace.clear();
    c.series.clear();
    c.sim.threads = 0;
    config = dump_config_yaml(c);
    auto add = [this](std::uint64_t v) { world = detail::mix64(world ^ v); };
    add(static_cast<std::uint64_t>(map.rows()) << 32 | static_cast<std::uint32_t>(map.cols()));
    for (mapping::Terrain t : map.terrain()) add(static_cast<std::uint64_t>(t));
    for (std::uint32_t k : classes) add(k);
    for (CellIndex c0 : starts) add(c0);
    add(hooks.phi ? hooks.phi->fingerprint() : 0);
  }

  void pack(Packer& out) const {
    out.put_string(config);
    out.put(world);
    out.put(static_cast<std::uint32_t>(embedded.size()));
    for (RobotId r : embedded) out.put(r);
    out.put_string(error);
  }
  bool unpack(Unpacker& in) {
    std::uint32_t n = 0;
    if (!in.get_string(config) || !in.get(world) || !in.get(n) || n > max_node_id) return false;
    embedded.resize(n);
    for (RobotId& r : embedded)
      if (!in.get(r)) return false;
    return in.get_string(error);
  }

  /// Why member `q` (`other`) and this one cannot run together; "" if they can.
  std::string conflict(std::uint32_t q, const Agreement& other) const {
    const std::string m = "member " + std::to_string(q);
    if (!other.error.empty()) return m + ": " + other.error;
    auto list = [](const std::vector<RobotId>& v) {
      std::string s;
      for (RobotId r : v) {
        if (!s.empty()) s += ',';
        s += std::to_string(r);
      }
      return s.empty() ? std::string("none") : s;
    };
    if (other.embedded != embedded)
      return m + " was given --embed " + list(other.embedded) + ", this one " + list(embedded) +
             " (every member needs the same list, in the same order)";
    if (other.config != config) {
      const auto [key, theirs, ours] = first_difference(other.config, config);
      return m + " runs a different configuration: " + key + " is " + theirs + " there and " +
             ours + " here (every member needs the same --config and --set)";
    }
    if (other.world != world)
      return m +
             " builds a different world from the same configuration (different map or "
             "task file contents, or a different --policy)";
    return {};
  }
};

/// Every member's Agreement, checked against this one's: the first conflict as bad input.
std::expected<void, RunError> agree_on_the_run(const Split& split, const Agreement& mine) {
  Packer out;
  mine.pack(out);
  std::string conflict;
  auto agreed =
      split.exchange(out.bytes(), "sent a malformed set-up message (is it the same hacfrl build?)",
                     [&](std::uint32_t q, Unpacker& u) {
                       Agreement theirs = mine;
                       if (!theirs.unpack(u)) return false;
                       if (conflict.empty()) conflict = mine.conflict(q, theirs);
                       return true;
                     });
  if (!agreed) return std::unexpected(RunError{false, "procs: " + agreed.error()});
  if (!mine.error.empty()) return std::unexpected(RunError{true, mine.error});
  if (!conflict.empty()) return std::unexpected(RunError{true, conflict});
  return {};
}

}  // namespace

std::expected<std::shared_ptr<const mapping::GridMap>, std::string> load_run_map(const FleetConfig& cfg) {
  auto loaded = load_map(cfg);
  if (!loaded) return std::unexpected(std::move(loaded.error()));
  return loaded->map;
}

namespace {
/// The task parameters for a file of `errands` errands: round robin takes the whole file
/// (it cycles through it, revealing tasks.count errands in all), the auction the first
/// tasks.count.
TaskParams errand_params(const FleetConfig& cfg, std::size_t errands) {
  TaskParams p = cfg.tasks;
  if (cfg.allocator == AllocatorKind::roundrobin) p.count = errands;
  return p;
}
}  // namespace

double stall_seconds(const FleetConfig& cfg) { return 3 * std::max(cfg.tasks.deadline_max, 60.0); }

std::expected<RunOutput, RunError> run_simulation(const FleetConfig& cfg, const RunHooks& hooks) {
  const auto wall_start = std::chrono::steady_clock::now();
  auto bad = [](std::string m) { return std::unexpected(RunError{true, std::move(m)}); };
  auto loaded = load_map(cfg);
  if (!loaded) return bad(loaded.error());
  // validate_config kept the outputs off map.path and tasks.file; these are the files they name.
  const std::vector<OutputFile> outputs = output_files(cfg);
  if (const auto hit = overwritten_input(outputs, loaded->inputs)) {
    const auto& [i, j] = *hit;
    return bad(outputs[i].by + ": " + outputs[i].path.string() + " is " + loaded->inputs[j].what +
               " (" + loaded->inputs[j].path.string() + "): writing it would destroy it");
  }
  const mapping::GridMap& map = *loaded->map;
  if (cfg.classes.empty()) return bad("robot_classes: at least one class is needed");
  SplitMix64 rng(detail::mix64(cfg.sim.seed ^ 0x666C656574ull /* "fleet" */));

  // Robots: classes and start cells.
  std::vector<std::uint32_t> classes = assign_classes(cfg, rng);
  // validate_config checked the classes with a share; with few robots some of them get none.
  if (cfg.robots > 0) {
    double carries = 0;
    for (std::uint32_t k : classes) carries = std::max(carries, cfg.classes[k].payload_capacity);
    if (cfg.tasks.payload_min > carries) {
      std::string none;
      for (std::size_t k = 0; k < cfg.classes.size(); ++k)
        if (cfg.classes[k].share > 0 &&
            std::find(classes.begin(), classes.end(), k) == classes.end()) {
          if (!none.empty()) none += ", ";
          none += cfg.classes[k].name;
        }
      return bad(
          "tasks.payload_min: " + format_number(cfg.tasks.payload_min) + " kg is more than " +
          (cfg.robots == 1 ? std::string("the one robot")
                           : "any of the " + std::to_string(cfg.robots) + " robots") +
          " carries (at most " + format_number(carries) + " kg): no task could be delivered" +
          (none.empty() ? std::string() : "; too few robots for a share of " + none));
    }
  }
  std::vector<CellIndex> starts;
  if (!loaded->starts.empty()) {
    if (loaded->starts.size() < cfg.robots)
      return bad(cfg.map.path + ": the instance has " + std::to_string(loaded->starts.size()) +
                             " agents, " + std::to_string(cfg.robots) + " robots were asked for");
    starts.assign(loaded->starts.begin(), loaded->starts.begin() + static_cast<std::ptrdiff_t>(cfg.robots));
  } else {
    starts = place_robots(map, cfg.robots, rng);
    if (starts.size() < cfg.robots)
      return bad("robots: " + std::to_string(cfg.robots) + " robots do not fit on the " +
                 std::to_string(map.passable_count()) + " free cells of the map (--robots)");
  }

  // Tasks, computed up front from the seed.
  std::vector<TaskInfo> tasks = loaded->errands.empty()
                                    ? generate_tasks(cfg.tasks, find_stations(map), cfg.sim.seed)
                                    : tasks_from_errands(errand_params(cfg, loaded->errands.size()),
                                                         loaded->errands, cfg.sim.seed);

  if (cfg.allocator == AllocatorKind::roundrobin && loaded->errands.empty())
    return bad("allocator: roundrobin needs errands: a LoRR instance (map.kind: lorr) or tasks.file");
  World world(loaded->map, cfg, classes, starts);
  if (cfg.network.partition_zone >= static_cast<std::int64_t>(world.zone_count()))
    return bad("network.partition_zone: " + std::to_string(cfg.network.partition_zone) +
               ", but the map has " + std::to_string(world.zone_count()) + " zones (0 to " +
               std::to_string(world.zone_count() - 1) + "; -1 = none)");
  if (!cfg.trace.empty() && !world.open_trace(cfg.trace)) return bad(cfg.trace + ": cannot write the trace file");

  const bool split_run = hooks.procs > 1;
  if (split_run && hooks.proc_index >= hooks.procs) return bad("procs: member index out of range");
  if (split_run && !hooks.join_group) return bad("procs: a split run needs a way to join the process group");
  if (split_run && !cfg.trace.empty())
    return bad("trace: a trace file needs the whole fleet in one process (drop --trace, or use --procs 1)");
  ActorSystem sys(SystemConfig{.mode = ClockMode::virtual_,
                               .workers = cfg.sim.threads,
                               .node = static_cast<NodeId>(split_run ? hooks.proc_index + 1 : 1),
                               .seed = cfg.sim.seed,
                               .name = "fleet",
                               .count_by_type = true});
  // The connection to the other processes: declared after the system, so it closes first.
  std::unique_ptr<ProcessGroup> group;
  if (split_run) {
    auto g = hooks.join_group(sys);
    if (!g) return std::unexpected(RunError{false, "procs: " + g.error()});
    group = std::move(*g);
    // Over the radio every message between actors takes at least latency_min (the greedy
    // and optimal dispatchers talk to robots directly): the members need not agree on every
    // epoch, only every latency_min (less 2 ns for the rounding of delays to ns).
    const bool radio_only = cfg.network.enabled && cfg.allocator == AllocatorKind::hacfrl;
    const auto lookahead = std::chrono::nanoseconds(
        radio_only ? std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(cfg.network.latency_min * 1e9)) - 2) : 0);
    sys.join_group(group.get(), lookahead);
  }
  Split split{group.get(), world.zone_count(), &world, {}, {}, {}, {}};
  std::string setup_error;  // told to the other members before this one gives up
  if (!hooks.embedded.empty()) {
    if (!split_run || hooks.embedded.size() >= hooks.procs)
      setup_error = "embedded robots need a split run with at least one zone member besides them";
    split.robot_member.assign(cfg.robots, -1);
    for (std::size_t i = 0; i < hooks.embedded.size() && setup_error.empty(); ++i) {
      const RobotId r = hooks.embedded[i];
      if (r >= cfg.robots || split.robot_member[r] >= 0)
        setup_error =
            "embedded robot " + std::to_string(r) + ": not a robot of this fleet, or given twice";
      else
        split.robot_member[r] = static_cast<std::int32_t>(hooks.procs - hooks.embedded.size() + i);
    }
  }
  if (split_run) {
    if (auto a = agree_on_the_run(split, Agreement(cfg, map, classes, starts, hooks, setup_error));
        !a)
      return std::unexpected(std::move(a.error()));
  } else if (!setup_error.empty()) {
    return bad(setup_error);
  }
  split.init();
  auto failed = [&](const std::string& why) { return std::unexpected(RunError{false, "procs: " + why}); };
  auto mine_robot = [&](RobotId r) { return split.robot_owner(r) == split.me(); };
  auto make_driver = [&](RobotId r, CellIndex at, double joules) -> std::unique_ptr<Driver> {
    if (hooks.make_driver) return hooks.make_driver(world, r, at, joules);
    return std::make_unique<SimDriver>(world, r, at, joules);
  };

  // Every free cell is an actor: the reservation point of Phase 2. A robot starts holding
  // its cell. Drones reserve in their own layer, where every cell of the map is open.
  // Edge servers: Phase 2 reallocation, and the Phase 3 monitors of the robots of their zone.
  // Both for the zones `here(zone)` picks, at the start and when a split run takes over a lost
  // member's zones; `salt` (0 at the start) keeps new actors' logical ids off the old ones'.
  bool any_aerial = false;
  for (RobotId r = 0; r < cfg.robots; ++r) any_aerial = any_aerial || world.aerial(r);
  auto spawn_zones = [&](auto&& here, const std::vector<CellIndex>& bodies, std::uint64_t salt) {
    std::vector<RobotId> ground_at(map.size(), no_robot), air_at(map.size(), no_robot);
    for (RobotId r = 0; r < cfg.robots; ++r) (world.aerial(r) ? air_at : ground_at)[bodies[r]] = r;
    for (std::size_t i = 0; i < map.size(); ++i) {
      const auto c = static_cast<CellIndex>(i);
      if (!here(world.zone_of(c))) continue;
      if (map.passable(c))
        world.set_cell_ref(c, false, sys.spawn_with<Cell>(SpawnOptions{cell_logical(c) ^ salt}, c, ground_at[c], ActorRef{}, &world));
      if (any_aerial)
        world.set_cell_ref(c, true, sys.spawn_with<Cell>(SpawnOptions{cell_logical(c) ^ 0xA1Aull ^ salt}, c, air_at[c], ActorRef{}, &world));
    }
    for (std::uint32_t z = 0; z < world.zone_count(); ++z)
      if (here(z)) world.set_edge_ref(z, sys.spawn_with<EdgeServer>(SpawnOptions{singleton_logical(100 + z) ^ salt}, &world, z));
  };
  const std::uint64_t cells = map.passable_count();
  spawn_zones([&](std::uint32_t z) { return split.mine(z); }, starts, 0);

  const ZeroAdjustment zero;
  const BidAdjustment* phi = hooks.phi ? hooks.phi.get() : &zero;
  ActorRef dispatcher;
  if ((cfg.allocator == AllocatorKind::greedy || cfg.allocator == AllocatorKind::optimal) && split.leader())
    dispatcher = sys.spawn_with<Dispatcher>(SpawnOptions{singleton_logical(1)}, &world, cfg.allocator);
  // The task source: it spawns the tasks, and answers monitors asking what a failed robot held.
  if (split.leader())
    world.set_task_source_ref(sys.spawn_with<TaskSource>(
        SpawnOptions{singleton_logical(2)}, &world, &cfg.auction, dispatcher, tasks,
        cfg.allocator == AllocatorKind::roundrobin, cfg.tasks.count));

  // A split run: every process learns the addresses of the others' actors (in a fixed
  // order of cells, layers, zones and robots, so only the addresses travel).
  // With `only` (a takeover): the cells and edge servers of those zones alone.
  auto exchange_directory = [&](bool robots, const std::vector<bool>* only = nullptr,
                                const std::string& what = "runs a different fleet (its directory does not match)")
      -> std::expected<void, std::string> {
    if (!group) return {};
    auto in_zone = [&](std::uint32_t z, std::uint32_t owner) { return split.owner(z) == owner && (!only || (*only)[z]); };
    auto walk = [&](std::uint32_t owner, auto&& visit) {
      if (!robots) {
        for (std::size_t i = 0; i < map.size(); ++i) {
          const auto c = static_cast<CellIndex>(i);
          if (!in_zone(world.zone_of(c), owner)) continue;
          if (map.passable(c)) visit([&] { return world.cell_ref(c, false); }, [&](ActorRef a) { world.set_cell_ref(c, false, a); });
          if (any_aerial) visit([&] { return world.cell_ref(c, true); }, [&](ActorRef a) { world.set_cell_ref(c, true, a); });
        }
        for (std::uint32_t z = 0; z < world.zone_count(); ++z)
          if (in_zone(z, owner))
            visit([&] { return world.zone_edge_ref(z); }, [&](ActorRef a) { world.set_edge_ref(z, a); });
        if (owner == 0 && !only) {
          visit([&] { return dispatcher; }, [&](ActorRef a) { dispatcher = a; });
          visit([&] { return world.task_source_ref(); }, [&](ActorRef a) { world.set_task_source_ref(a); });
        }
      } else {
        for (RobotId r = 0; r < cfg.robots; ++r)
          if (split.robot_owner(r) == owner)
            visit([&] { return world.robot_ref(r); }, [&](ActorRef a) { world.set_robot_ref(r, a); });
      }
    };
    Packer out;
    walk(split.me(), [&](auto get, auto) { out.put(get().bits()); });
    return split.exchange(out.bytes(), what,
                          [&](std::uint32_t q, Unpacker& u) {
                            bool ok = true;
                            walk(q, [&](auto, auto set) {
                              std::uint64_t bits = 0;
                              ok = ok && u.get(bits);
                              if (ok) set(ActorRef::from_bits(bits));
                            });
                            return ok;
                          });
  };
  if (auto d = exchange_directory(false); !d) return failed(d.error());

  // What the other processes have of our robots' records (they start from the same
  // defaults): a record is sent again when it changed.
  std::vector<RobotRecord> sent_robot;
  std::vector<FailureRecord> sent_failure;
  if (group) {
    sent_robot.resize(cfg.robots);
    sent_failure.resize(cfg.robots);
    for (RobotId r = 0; r < cfg.robots; ++r) {
      sent_robot[r] = world.robot_record(r);
      sent_failure[r] = world.failure_record(r);
    }
  }
  RobotEnv env{&world, &cfg.auction, &cfg.reservation, &cfg.sim, &cfg.tasks, phi, dispatcher, &cfg.faults};
  for (RobotId r = 0; r < cfg.robots; ++r) {
    if (!mine_robot(r)) continue;
    auto driver = make_driver(r, starts[r], -1);
    world.set_robot_ref(r, sys.spawn_with<Robot>(SpawnOptions{robot_logical(r)}, env, r, std::move(driver)));
  }
  if (auto d = exchange_directory(true); !d) return failed(d.error());
  // Phase 3 fault injection, drawn up front from the seed: who crashes (or is drained) when,
  // and when a crashed robot comes back.
  struct Fault {
    std::uint64_t tick;
    RobotId robot;
    enum class Kind : std::uint8_t { crash, drain, recover } kind;
    bool operator<(const Fault& o) const {
      return tick != o.tick ? tick < o.tick : robot != o.robot ? robot < o.robot : kind < o.kind;
    }
  };
  std::vector<Fault> faults;
  {
    const FaultParams& f = cfg.faults;
    SplitMix64 frng(detail::mix64(cfg.sim.seed ^ 0x6661756C74ull /* "fault" */));
    std::vector<RobotId> order(cfg.robots);
    for (RobotId r = 0; r < cfg.robots; ++r) order[r] = r;
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[frng.below(i)]);
    const auto crashes = static_cast<std::size_t>(std::llround(f.crash_fraction * static_cast<double>(cfg.robots)));
    const auto drains = std::min(cfg.robots - crashes,
                                 static_cast<std::size_t>(std::llround(f.drain_fraction * static_cast<double>(cfg.robots))));
    auto tick_at = [&](double s) { return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(s / world.tick_seconds()))); };
    for (std::size_t i = 0; i < crashes + drains; ++i) {
      const double at = f.crash_start + frng.uniform() * (f.crash_end - f.crash_start);
      const bool crash = i < crashes;
      faults.push_back({tick_at(at), order[i], crash ? Fault::Kind::crash : Fault::Kind::drain});
      if (crash && f.recover_after > 0) faults.push_back({tick_at(at + f.recover_after), order[i], Fault::Kind::recover});
    }
    std::sort(faults.begin(), faults.end());
  }
  std::size_t next_fault = 0;
  std::vector<std::uint32_t> incarnation(cfg.robots, 0);
  std::vector<std::uint32_t> rescued(cfg.robots, 0);
  std::vector<double> rescued_flat_at(cfg.robots, -1);  // the depleted_at each rescue answered
  std::vector<RobotId> respawned;  // this tick, by this process
  bool others_respawned = false;   // this tick, by another process
  // A fresh robot actor in the old body, at the cell it stopped in, with `joules`: nothing
  // of its former state survives. Its incarnation is above every one it had (comebacks,
  // rescues and failure verdicts all raise it).
  auto respawn = [&](RobotId r, double joules) {
    const std::uint32_t inc = world.robot_record(r).incarnation + 1;
    auto driver = make_driver(r, world.position(r), joules);
    world.robot_record(r).activity = RobotActivity::idle;
    world.set_robot_ref(
        r, sys.spawn_with<Robot>(SpawnOptions{robot_logical(r) ^ detail::mix64(inc)}, env, r,
                                 std::move(driver), inc));
    respawned.push_back(r);
  };
  auto inject = [&](std::uint64_t tick) {
    respawned.clear();
    others_respawned = false;
    for (; next_fault < faults.size() && faults[next_fault].tick <= tick; ++next_fault) {
      const Fault& f = faults[next_fault];
      if (!mine_robot(f.robot)) {  // the process that runs it injects it
        if (f.kind == Fault::Kind::recover) {
          ++incarnation[f.robot];
          others_respawned = true;
        }
        continue;
      }
      switch (f.kind) {
        case Fault::Kind::crash: sys.send(world.robot_ref(f.robot), Crash{}); break;
        case Fault::Kind::drain: sys.send(world.robot_ref(f.robot), Drain{}); break;
        case Fault::Kind::recover:  // with the energy it had
          ++incarnation[f.robot];
          respawn(f.robot, world.robot_record(f.robot).battery *
                               world.robot_class(f.robot).battery_capacity);
          break;
      }
    }
    // Staff swap the battery of a robot that ran flat sim.rescue_after s ago. Every process
    // sees the same records between two ticks, so all of them count it in the same tick.
    if (cfg.sim.rescue_after <= 0) return;
    const double now = static_cast<double>(tick) * world.tick_seconds();
    for (RobotId r = 0; r < cfg.robots; ++r) {
      const RobotRecord& rr = world.robot_record(r);
      if (rr.activity != RobotActivity::dead || rr.depleted_at < 0 ||
          rr.depleted_at == rescued_flat_at[r] ||
          now + 1e-9 < rr.depleted_at + cfg.sim.rescue_after)
        continue;
      rescued_flat_at[r] = rr.depleted_at;
      ++rescued[r];
      if (mine_robot(r))
        respawn(r, world.robot_class(r).battery_capacity);
      else
        others_respawned = true;
    }
  };

  const bool round_robin = cfg.allocator == AllocatorKind::roundrobin;
  const std::size_t total_tasks =
      round_robin ? cfg.tasks.count : tasks.size();  // round robin: the errands to reveal

  // A split run, between two ticks: the addresses of robots that came back this tick (all
  // processes know when one does: the fault plan is drawn from the seed).
  auto exchange_respawned = [&]() -> std::expected<void, std::string> {
    if (!group || (respawned.empty() && !others_respawned)) return {};
    Packer out;
    out.put_robots(respawned, [&](RobotId r) { return world.robot_ref(r).bits(); });
    return split.exchange(out.bytes(), "sent a malformed list of robots", [&](std::uint32_t q, Unpacker& u) {
      return u.get_robots<std::uint64_t>(
          [&](RobotId r, std::uint64_t) { return r < cfg.robots && split.robot_owner(r) == q; },
          [&](RobotId r, std::uint64_t bits) { world.set_robot_ref(r, ActorRef::from_bits(bits)); });
    });
  };
  std::vector<World::Counters> member_counters(split.procs(), World::Counters{});
  std::vector<std::uint64_t> last_heard(split.procs(), 0);
  // ... and after each tick's run, before it is committed: where our robots' bodies go, the
  // records that changed, and our counters, so that every process commits the same tick.
  auto exchange_tick = [&](std::uint64_t tick) -> std::expected<void, std::string> {
    if (!group) return {};
    std::vector<RobotId> moved, changed, changed_failure;
    for (RobotId r = 0; r < cfg.robots; ++r) {
      // Failure records are written by the robot's monitor, its home zone's edge server.
      if (split.mine(world.home_zone(r)) &&
          std::memcmp(&sent_failure[r], &world.failure_record(r), sizeof(FailureRecord)) != 0)
        changed_failure.push_back(r);
      if (!mine_robot(r)) continue;
      if (world.pending_position(r) != world.position(r)) moved.push_back(r);
      if (std::memcmp(&sent_robot[r], &world.robot_record(r), sizeof(RobotRecord)) != 0) changed.push_back(r);
    }
    Packer out;
    out.put(tick);
    out.put(world.local_counters());
    out.put_robots(moved, [&](RobotId r) { return world.pending_position(r); });
    out.put_robots(changed, [&](RobotId r) { return sent_robot[r] = world.robot_record(r); });
    out.put_robots(changed_failure, [&](RobotId r) { return sent_failure[r] = world.failure_record(r); });
    auto read = [&](std::uint32_t q, Unpacker& u) {
      std::uint64_t their_tick = 0;
      World::Counters& theirs = member_counters[q];  // a lost member's last ones stay counted
      if (!u.get(their_tick) || their_tick != tick || !u.get(theirs)) return false;
      last_heard[q] = tick;
      auto owned = [&](RobotId r, const auto&) { return r < cfg.robots && split.robot_owner(r) == q; };
      auto monitored = [&](RobotId r, const auto&) { return r < cfg.robots && split.owner(world.home_zone(r)) == q; };
      return u.get_robots<CellIndex>([&](RobotId r, CellIndex c) { return owned(r, c) && c < map.size(); },
                                     [&](RobotId r, CellIndex c) { world.move_body(r, c); }) &&
             u.get_robots<RobotRecord>(owned, [&](RobotId r, const RobotRecord& rec) { world.set_robot_record(r, rec); }) &&
             u.get_robots<FailureRecord>(monitored,
                                         [&](RobotId r, const FailureRecord& rec) { world.set_failure_record(r, rec); });
    };
    if (auto e = split.exchange(out.bytes(), "sent a malformed tick " + std::to_string(tick), read); !e) return e;
    World::Counters others{};
    for (std::uint32_t q = 0; q < split.procs(); ++q)
      if (q != split.me())
        for (std::size_t i = 0; i < others.size(); ++i) others[i] += member_counters[q][i];
    world.set_other_counters(others);
    return {};
  };

  // A split run that lost a member (its process ended: killed, crashed): at the first tick
  // boundary after a round it missed (the same boundary in every survivor), the others
  // take over. Its robots are lost: failed at once, bodies left where they were; its zones
  // go to the surviving zone members in turn, with new cell actors (held by the bodies in
  // them) and edge servers; the tasks its robots held are reallocated as for a failure
  // verdict; the survivors' robots ask the new cells again for what they need.
  std::uint32_t generation = 0;
  std::vector<WallStats::LostMember> out_lost;
  auto take_over = [&](std::uint64_t tick) -> std::expected<void, std::string> {
    if (!group) return {};
    std::vector<std::uint32_t> fresh;
    for (const ProcessGroup::Loss& l : group->losses())
      if (l.round < group->rounds() && !split.lost[l.member]) fresh.push_back(l.member);
    if (fresh.empty()) return {};
    for (std::uint32_t m : fresh) {
      if (m == 0) return std::unexpected("member 0, which leads the run and holds its tasks, is gone");
      split.lost[m] = true;
      out_lost.push_back({m, tick, last_heard[m]});
      spdlog::warn("fleet: member {} is lost (it took part up to tick {}); member {} takes over after tick {}", m,
                   last_heard[m], split.me(), tick);
    }
    ++generation;
    std::vector<RobotId> lost_robots;
    for (RobotId r = 0; r < cfg.robots; ++r)
      if (split.lost[split.robot_owner(r)] && !world.robot_lost(r)) {
        world.set_robot_lost(r);
        world.robot_record(r).activity = RobotActivity::dead;
        lost_robots.push_back(r);
      }
    std::vector<std::uint32_t> heirs;
    for (std::uint32_t q = 0; q < split.zone_members(); ++q)
      if (!split.lost[q]) heirs.push_back(q);
    std::vector<bool> adopted(world.zone_count(), false);
    std::size_t turn = 0;
    for (std::uint32_t z = 0; z < world.zone_count(); ++z)
      if (split.lost[split.zone_owner[z]]) {
        split.zone_owner[z] = heirs[turn++ % heirs.size()];
        adopted[z] = true;
      }
    // New cells, held by whoever stands in them, and edge servers in the zones adopted here;
    // their addresses to everyone.
    std::vector<CellIndex> bodies(cfg.robots);
    for (RobotId r = 0; r < cfg.robots; ++r) bodies[r] = world.position(r);
    spawn_zones([&](std::uint32_t z) { return adopted[z] && split.mine(z); }, bodies,
                detail::mix64(0x4C4F5354ull /* "LOST" */ + generation));
    if (auto e = exchange_directory(false, &adopted, "sent the wrong addresses of the cells it took over"); !e) return e;
    // What the lost robots held: member 0 has the task records.
    std::map<RobotId, std::vector<HeldTask>> held;
    if (split.leader()) {
      for (RobotId r : lost_robots)
        for (TaskId id : world.held_at_last_tick(r)) held[r].push_back(world.held_task(r, id));
    }
    Packer list;
    list.put(static_cast<std::uint32_t>(held.size()));
    for (const auto& [r, held_tasks] : held) {
      list.put(r);
      const auto n = static_cast<std::uint32_t>(std::min<std::size_t>(held_tasks.size(), Heartbeat::max_tasks));
      list.put(n);
      for (std::uint32_t i = 0; i < n; ++i) list.put(held_tasks[i]);
      // More than a heartbeat carries (a long queue): the rest go back to the auction.
      for (std::size_t i = n; i < held_tasks.size(); ++i) sys.send(held_tasks[i].actor, GiveBack{held_tasks[i].info.id, r});
    }
    std::map<RobotId, std::vector<HeldTask>> told;
    auto read = [&](std::uint32_t q, Unpacker& u) {
      if (q != 0) return u.done();
      std::uint32_t robots = 0;
      if (!u.get(robots)) return false;
      for (std::uint32_t i = 0; i < robots; ++i) {
        RobotId r = 0;
        std::uint32_t n = 0;
        if (!u.get(r) || !u.get(n) || r >= cfg.robots || n > Heartbeat::max_tasks) return false;
        auto& v = told[r];
        v.resize(n);
        for (HeldTask& t : v)
          if (!u.get(t)) return false;
      }
      return true;
    };
    Packer none;
    if (auto e = split.exchange(split.leader() ? list.bytes() : none.bytes(), "sent a malformed list of lost tasks", read); !e)
      return e;
    if (split.leader()) told = std::move(held);
    // The verdicts, by each lost robot's monitor (its home zone's edge server, now here).
    for (RobotId r : lost_robots) {
      if (!split.mine(world.home_zone(r))) continue;
      RobotLost l;
      l.beat.robot = r;
      l.beat.incarnation = world.robot_record(r).incarnation;
      l.beat.cell = world.position(r);
      l.beat.aerial = world.aerial(r);
      l.beat.battery = world.robot_record(r).battery;
      const auto& told_tasks = told[r];
      l.beat.task_count = static_cast<std::uint32_t>(std::min<std::size_t>(told_tasks.size(), Heartbeat::max_tasks));
      for (std::uint32_t i = 0; i < l.beat.task_count; ++i) l.beat.tasks[i] = told_tasks[i];
      l.since = static_cast<double>(last_heard[split.robot_owner(r)]) * world.tick_seconds();
      sys.send(world.zone_edge_ref(world.home_zone(r)), l);
    }
    for (RobotId r = 0; r < cfg.robots; ++r)
      if (mine_robot(r) && !world.robot_lost(r)) sys.send(world.robot_ref(r), CellsReplaced{});
    if (split.leader())
      for (TaskId id = 0; id < world.task_count(); ++id) {
        const TaskRecord& t = world.task_record(id);
        if (t.state == TaskRecord::State::open && t.actor) sys.send(t.actor, RobotsLost{});
      }
    return {};
  };

  // Advance tick by tick; every tick is committed and validated.
  const double dt = world.tick_seconds();
  const auto horizon_ticks = static_cast<std::uint64_t>(std::ceil(cfg.sim.horizon() / dt));
  std::vector<double> tick_ms;
  tick_ms.reserve(std::min<std::uint64_t>(horizon_ticks, 1'000'000));
  std::uint64_t k = 0;
  std::uint64_t last_progress_tick = 0, last_ended = 0;
  bool stalled = false;
  // A run without a fixed duration ends when every task has ended, or when nothing has
  // ended for a long stretch while some task was open (tasks held by robots that can no
  // longer deliver them).
  const double stall_limit = stall_seconds(cfg);
  while (k < horizon_ticks) {
    ++k;
    const auto t0 = std::chrono::steady_clock::now();
    inject(k);
    if (auto e = exchange_respawned(); !e) return failed(e.error());
    const RunSummary ran = sys.run(Time{static_cast<std::int64_t>(std::llround(static_cast<double>(k) * dt * 1e9))});
    if (ran.group_failed) return failed(group->error());
    if (auto e = exchange_tick(k); !e) return failed(e.error());
    world.commit_tick(k);
    // For the monitors' HeldBy, and a takeover of a lost member's robots.
    if ((cfg.faults.heartbeats || group) && split.leader()) world.update_held();
    if (auto e = take_over(k); !e) return failed(e.error());
    if (hooks.after_tick) hooks.after_tick(k);
    if (hooks.stop_requested && hooks.stop_requested->load(std::memory_order_relaxed))
      return std::unexpected(RunError{false, "interrupted at tick " + std::to_string(k) + " (signal)"});
    tick_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    const std::uint64_t ended = world.tasks_completed() + world.tasks_expired();
    if (hooks.on_progress && split.leader()) hooks.on_progress(ended, total_tasks, static_cast<double>(k) * dt);
    // Waiting for the next arrival with every task so far ended is no stall.
    if (ended != last_ended || ended >= world.tasks_created()) {
      last_ended = ended;
      last_progress_tick = k;
    }
    bool stop = false;
    if (cfg.sim.duration <= 0) {
      if (ended >= total_tasks)
        stop = true;
      else if (static_cast<double>(k - last_progress_tick) * dt > stall_limit)
        stop = stalled = true;
    }
    if (hooks.on_tick && split.leader()) {
      TickView v;
      v.tick = k;
      v.time = static_cast<double>(k) * dt;
      v.sample = world.series().empty() ? nullptr : &world.series().back();
      v.positions = world.positions();
      v.map_rows = map.rows();
      v.map_cols = map.cols();
      v.tasks_created = world.tasks_created();
      v.tasks_completed = world.tasks_completed();
      v.tasks_expired = world.tasks_expired();
      v.deadlocks = world.deadlocks();
      for (RobotId i = 0; i < cfg.robots; ++i) v.failures += world.failure_record(i).failures;
      v.last = stop || k == horizon_ticks;
      hooks.on_tick(v);
    }
    if (stop) break;
  }
  if (!world.close_trace())
    return std::unexpected(RunError{false, cfg.trace + ": writing the trace failed (is the disk full?)"});
  // A split run: the other members send their message counts to member 0 and are done.
  struct TypeCount {
    std::uint64_t count = 0, bytes = 0;
  };
  std::map<std::string, TypeCount> remote_types;
  std::uint64_t remote_dead = 0, remote_delivered = 0, remote_hash = 0;
  if (group) {
    const SystemStats st = sys.stats();
    Packer out;
    if (!split.leader()) {
      out.put(st.dead_letters);
      out.put(st.delivered);
      out.put(sys.trace_hash());
      out.put(static_cast<std::uint32_t>(st.by_type.size()));
      for (const TypeStats& t : st.by_type) {
        out.put(static_cast<std::uint32_t>(t.name.size()));
        for (char ch : t.name) out.put(ch);
        out.put(t.count);
        out.put(t.payload_bytes);
      }
    }
    auto read = [&](std::uint32_t q, Unpacker& u) {
      if (q == 0) return u.done();  // member 0 sends nothing (and the others ignore what they get)
      std::uint64_t dead = 0, delivered = 0, hash = 0;
      std::uint32_t n = 0;
      bool ok = u.get(dead) && u.get(delivered) && u.get(hash) && u.get(n);
      for (std::uint32_t i = 0; ok && i < n; ++i) {
        std::uint32_t len = 0;
        ok = u.get(len) && len < 256;
        std::string name(ok ? len : 0, ' ');
        for (std::uint32_t j = 0; ok && j < len; ++j) ok = u.get(name[j]);
        TypeCount tc;
        ok = ok && u.get(tc.count) && u.get(tc.bytes);
        if (ok) {
          remote_types[name].count += tc.count;
          remote_types[name].bytes += tc.bytes;
        }
      }
      if (!ok) return false;
      remote_dead += dead;
      remote_delivered += delivered;
      remote_hash += hash;
      return true;
    };
    if (auto e = split.exchange(out.bytes(), "sent malformed totals", read); !e) return failed(e.error());
    if (!split.leader()) {
      RunOutput partial;
      partial.complete = false;
      return partial;
    }
  }
  // Aggregate, in index order (deterministic).
  RunOutput out;
  out.stalled = stalled;
  Results& r = out.results;
  r.map_name = map.name();
  r.map_rows = map.rows();
  r.map_cols = map.cols();
  r.free_cells = map.passable_count();
  r.robots = cfg.robots;
  r.robots_per_free_cell = static_cast<double>(cfg.robots) / static_cast<double>(std::max<std::uint64_t>(1, r.free_cells));
  r.allocator = std::string(to_string(cfg.allocator));
  r.seed = cfg.sim.seed;
  r.cell_actors = cells;
  r.ticks = k;
  r.tick_seconds = dt;
  r.sim_seconds = static_cast<double>(k) * dt;
  r.tasks_created = world.task_count();
  std::vector<double> completion, latency, wall_latency_us;
  double task_energy = 0;
  std::uint64_t overdue = 0;  // pending at the end, past their deadline: late at best
  for (TaskId id = 0; id < world.task_count(); ++id) {
    const TaskRecord& t = world.task_record(id);
    switch (t.state) {
      case TaskRecord::State::on_time: ++r.tasks_completed_on_time; break;
      case TaskRecord::State::late: ++r.tasks_completed_late; break;
      case TaskRecord::State::expired:
        ++r.tasks_expired;
        if (t.blocked) ++r.tasks_expired_blocked;
        if (t.unreachable) ++r.tasks_expired_unreachable;
        break;
      default:
        ++r.tasks_pending;
        if (t.info.deadline < r.sim_seconds) ++overdue;
        break;
    }
    if (t.completed >= 0) {
      completion.push_back(t.completed - t.info.created);
      task_energy += t.energy;
    }
    if (t.awarded >= 0 && t.first_announce >= 0) latency.push_back(t.awarded - t.first_announce);
    if (t.wall_award_ns > 0 && t.wall_announce_ns > 0)
      wall_latency_us.push_back(static_cast<double>(t.wall_award_ns - t.wall_announce_ns) * 1e-3);
    r.announcements += t.announcements;
    if (t.crowd_holds > 0) ++r.tasks_held;
    r.task_hold_seconds += t.crowd_holds * cfg.auction.crowd_wait;
    r.bids += t.bids;
    r.awards_rejected += t.rejections;
  }
  (void)task_energy;
  r.success_rate = r.tasks_created ? static_cast<double>(r.tasks_completed_on_time) / static_cast<double>(r.tasks_created) : 0;
  r.deadline_misses = r.tasks_completed_late + r.tasks_expired + overdue;
  r.completion_time = summarise(std::move(completion));
  r.auction_latency = summarise(std::move(latency));
  std::uint64_t tasks_with_deadlock = 0;
  r.heartbeats = cfg.faults.heartbeats;
  std::vector<double> detection, recovery, reassignment;
  for (RobotId i = 0; i < cfg.robots; ++i) {
    const RobotRecord& rr = world.robot_record(i);
    const FailureRecord& fr = world.failure_record(i);
    r.robots_crashed += rr.crashes;
    r.robots_recovered += incarnation[i];
    r.failures_detected += fr.failures;
    r.false_alarms += fr.false_alarms;
    r.tasks_reallocated_after_failure += fr.tasks_reallocated;
    r.tasks_requeued_after_failure += fr.tasks_requeued;
    r.tasks_lost_with_robot += fr.tasks_lost;
    r.delay_verdicts += fr.delay_verdicts;
    if (fr.detected_at >= 0 && fr.reassigned_at >= fr.detected_at) reassignment.push_back(fr.reassigned_at - fr.detected_at);
    if (rr.crashed_at >= 0 && fr.detected_at >= rr.crashed_at) {
      detection.push_back(fr.detected_at - rr.crashed_at);
      recovery.push_back(std::max(fr.reassigned_at, fr.detected_at) - rr.crashed_at);
    }
    r.energy_total_j += rr.energy_used;
    r.distance_cells += rr.cells_moved;
    r.charging_trips += rr.charging_trips;
    r.robots_depleted += rr.depleted ? 1 : 0;
    r.robots_rescued += rescued[i];
    r.robot_seconds_waiting += rr.seconds_waiting;
    r.longest_wait = std::max(r.longest_wait, rr.longest_wait);
    tasks_with_deadlock += rr.tasks_with_deadlock;
  }
  r.network = cfg.network.enabled;
  r.radio_messages = world.radio_messages();
  r.radio_lost = world.radio_lost();
  r.radio_relayed = world.radio_relayed();
  r.radio_bytes = world.radio_bytes();
  if (r.sim_seconds > 0) {
    r.radio_bytes_per_second = static_cast<double>(r.radio_bytes) / r.sim_seconds;
    r.radio_messages_per_second = static_cast<double>(r.radio_messages) / r.sim_seconds;
    r.radio_bytes_per_robot_second = r.radio_bytes_per_second / static_cast<double>(std::max<std::size_t>(1, cfg.robots));
  }
  // Unresolved deadlocks: cycles of the wait-for edges (each robot waits for at most one)
  // among the robots still blocked at the end. A crashed robot waits for nobody.
  {
    std::vector<std::uint8_t> state(cfg.robots, 0);  // 0 new, 1 on the current walk, 2 done
    for (RobotId s = 0; s < cfg.robots; ++s) {
      RobotId v = s;
      std::vector<RobotId> walk;
      while (v < cfg.robots && state[v] == 0) {
        state[v] = 1;
        walk.push_back(v);
        const RobotRecord& rr = world.robot_record(v);
        v = rr.activity == RobotActivity::dead ? no_robot : rr.blocked_on;
      }
      if (v < cfg.robots && state[v] == 1) ++r.deadlocks_at_end;  // closed a cycle on this walk
      for (RobotId w : walk) state[w] = 2;
    }
  }
  r.detection_time = summarise(std::move(detection));
  r.recovery_time = summarise(std::move(recovery));
  r.reassignment_time = summarise(std::move(reassignment));
  const std::uint64_t completed = r.tasks_completed_on_time + r.tasks_completed_late;
  r.energy_per_task_j = completed ? r.energy_total_j / static_cast<double>(completed) : 0;
  r.vertex_conflicts = world.vertex_conflicts();
  r.edge_conflicts = world.edge_conflicts();
  r.reservation = cfg.reservation.enabled;
  r.window = cfg.reservation.window;
  r.reservations = world.reservations();
  r.deadlocks_detected = world.deadlocks();
  r.resolved_by_yield = world.resolved_by_yield();
  r.resolved_by_edge = world.resolved_by_edge();
  r.livelocks = world.livelocks();
  r.make_way = world.make_ways();
  r.deadlock_frequency =
      completed ? 100.0 * static_cast<double>(tasks_with_deadlock) / static_cast<double>(completed) : 0;
  SystemStats st = sys.stats();
  for (const TypeStats& t : st.by_type) {
    MessageCount& m = r.messages[std::string(t.name)];
    m.count = t.count;
    m.bytes = t.payload_bytes + 64 * t.count;
    r.messages_total += t.count;
  }
  for (const auto& [name, t] : remote_types) {
    MessageCount& m = r.messages[name];
    m.count += t.count;
    m.bytes += t.bytes + 64 * t.count;
    r.messages_total += t.count;
  }
  st.delivered += remote_delivered;
  r.dead_letters = st.dead_letters + remote_dead;
  {
    std::uint64_t reservation_msgs = 0, detection_msgs = 0;
    for (const auto& [name, m] : r.messages) {
      if (name == "fleet.Reserve" || name == "fleet.Release" || name == "fleet.Granted" || name == "fleet.Waiting")
        reservation_msgs += m.count;
      if (name == "fleet.Probe" || name == "fleet.Yield" || name == "fleet.MakeWay") detection_msgs += m.count;
    }
    const double robot_ticks = static_cast<double>(cfg.robots) * static_cast<double>(std::max<std::uint64_t>(k, 1));
    r.reservation_messages_per_robot_tick = static_cast<double>(reservation_msgs) / robot_ticks;
    r.detection_messages_per_robot_tick = static_cast<double>(detection_msgs) / robot_ticks;
  }
  r.trace_hash = sys.trace_hash() + remote_hash;
  if (cfg.allocator == AllocatorKind::hacfrl)
    compare_with_optimal(world, 1.0, cfg.auction.lambda2, r);

  WallStats& w = out.wall;
  w.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const Distribution ticks = summarise(tick_ms);
  w.ms_per_tick_mean = ticks.mean;
  w.ms_per_tick_p95 = ticks.p95;
  w.messages_per_second = w.wall_seconds > 0 ? static_cast<double>(st.delivered) / w.wall_seconds : 0;
  w.threads = sys.worker_count();
  w.procs = split.procs();
  w.lockstep_rounds = group ? group->rounds() : 0;
  w.members_lost = out_lost;
  w.auction_wall_us_mean = summarise(std::move(wall_latency_us)).mean;
  out.series = world.series();
  return out;
}

}  // namespace hac::fleet
