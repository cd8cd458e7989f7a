#include "hac/fleet/config_io.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <concepts>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <system_error>
#include <type_traits>
#include <utility>

#include "hac/fleet/results_io.hpp"
#include "hac/mapping/movingai.hpp"

namespace hac::fleet {
namespace {

// ---------------------------------------------------------------------------------------------
// Names of the enumerations.

constexpr std::array all_map_kinds = {MapSource::Kind::generated, MapSource::Kind::movingai,
                                      MapSource::Kind::lorr};
constexpr std::array all_allocators = {AllocatorKind::hacfrl, AllocatorKind::greedy,
                                       AllocatorKind::optimal, AllocatorKind::roundrobin};

std::string_view enum_name(MapSource::Kind k) {
  return map_kind_name(k);
}
std::string_view enum_name(AllocatorKind k) {
  return to_string(k);
}
template <class E>
constexpr const auto& enum_values() {
  if constexpr (std::is_same_v<E, MapSource::Kind>)
    return all_map_kinds;
  else
    return all_allocators;
}

/// "a, b or c".
template <class E>
std::string enum_choices() {
  std::string s;
  const auto& values = enum_values<E>();
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) s += i + 1 == values.size() ? " or " : ", ";
    s += enum_name(values[i]);
  }
  return s;
}

template <class E>
std::optional<E> enum_from_name(std::string_view name) {
  for (E e : enum_values<E>())
    if (enum_name(e) == name) return e;
  return std::nullopt;
}

template <class E>
bool is_known(E e) {
  const auto& values = enum_values<E>();
  return std::find(values.begin(), values.end(), e) != values.end();
}

// ---------------------------------------------------------------------------------------------
// Scalars as text.

/// Shortest text that reads back as exactly `v` (std::to_chars: locale-independent).
std::string number_text(double v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

bool is_yaml_special(std::string_view s) {
  static constexpr std::string_view special[] = {"true", "false", "yes",  "no", "on",   "off",
                                                 "y",    "n",     "null", "~",  ".inf", ".nan"};
  std::string lower(s);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower.starts_with('+') || lower.starts_with('-')) lower.erase(0, 1);
  return std::find(std::begin(special), std::end(special), lower) != std::end(special);
}

bool looks_like_number(std::string_view s) {
  if (s.starts_with('+') || s.starts_with('-')) s.remove_prefix(1);
  double d = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), d);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

/// A string as a YAML scalar: plain when that reads back as the same string, else quoted.
std::string string_text(std::string_view s) {
  const bool plain = !s.empty() && !is_yaml_special(s) && !looks_like_number(s) &&
                     s.front() != '-' && s.front() != '.' &&
                     std::all_of(s.begin(), s.end(), [](unsigned char c) {
                       return std::isalnum(c) || c == '_' || c == '-' || c == '.' || c == '/';
                     });
  if (plain) return std::string(s);
  std::string q = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        q += "\\\"";
        break;
      case '\\':
        q += "\\\\";
        break;
      case '\n':
        q += "\\n";
        break;
      case '\t':
        q += "\\t";
        break;
      case '\r':
        q += "\\r";
        break;
      default:
        if (c < 0x20) {
          static constexpr char hex[] = "0123456789abcdef";
          q += "\\x";
          q += hex[c >> 4];
          q += hex[c & 15];
        } else {
          q += static_cast<char>(c);
        }
    }
  }
  q += '"';
  return q;
}

std::string value_text(double v) {
  return number_text(v);
}
std::string value_text(bool v) {
  return v ? "true" : "false";
}
std::string value_text(const std::string& v) {
  return string_text(v);
}
template <std::integral T>
std::string value_text(T v) {
  return std::to_string(v);
}
template <class E>
requires std::is_enum_v<E> std::string value_text(E v) {
  return std::string(enum_name(v));
}

std::string quote(std::string_view s) {
  return "\"" + std::string(s) + "\"";
}

// ---------------------------------------------------------------------------------------------
// Ranges of numeric keys.

constexpr double inf = std::numeric_limits<double>::infinity();

/// The values a numeric key may take: lo..hi, each end open or closed.
struct Range {
  double lo = -inf;
  double hi = inf;
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  /// What `v` (outside the range) breaks: "must be greater than 0", "must be in (0, 1)"...
  /// A bound far from the other one (a mere sanity cap) is left out of the sentence.
  std::string rule(double v) const {
    const bool low = lo_open ? !(v > lo) : !(v >= lo);
    const bool cap = hi == inf || hi > 1000 * std::max(1.0, std::fabs(lo));
    if (low && cap) {
      if (lo == 0) return lo_open ? "must be greater than 0" : "must not be negative";
      return (lo_open ? "must be greater than " : "must be at least ") + number_text(lo);
    }
    return std::string("must be in ") + (lo_open ? "(" : "[") + number_text(lo) + ", " +
           number_text(hi) + (hi_open ? ")" : "]");
  }
};

constexpr Range any_value{};
constexpr Range positive{0, inf, true, false};
constexpr Range non_negative{0, inf, false, false};
constexpr Range at_least_one{1, inf, false, false};
constexpr Range at_least_two{2, inf, false, false};
constexpr Range at_least_four{4, inf, false, false};
constexpr Range open_unit{0, 1, true, true};       ///< (0, 1)
constexpr Range unit_fraction{0, 1, false, true};  ///< [0, 1)
constexpr Range robot_count{1, static_cast<double>(mapping::max_map_cells), false, false};
constexpr Range thread_count{0, 1024, false, false};
/// Simulated seconds: at most about 31 years (virtual time counts nanoseconds in 63 bits).
constexpr Range sim_seconds{0, 1e9, false, false};
/// Tasks are made before the run (about 100 bytes each): 10 million is about 1 GB.
constexpr Range task_count{1, 1e7, false, false};

// ---------------------------------------------------------------------------------------------
// The schema: one function per struct names its keys, in file order, with a comment each.
// Four visitors walk it: Parser (YAML -> struct), Dumper (struct -> YAML), RangeChecker and
// KeyLister. A visitor has leaf(key, member, doc[, range]), section(key, struct, doc) and
// list(key, vector<RobotClass>, doc).

template <class T, class U>
concept Is = std::same_as<std::remove_const_t<T>, U>;

template <class V, Is<mapping::WarehouseParams> W>
void fields(V& v, W& w) {
  // Ranges are mapping::validate_warehouse_params's to check.
  v.leaf("shelf_block_rows", w.shelf_block_rows, "shelf blocks stacked top to bottom");
  v.leaf("shelf_block_cols", w.shelf_block_cols, "shelf blocks side by side");
  v.leaf("shelf_block_height", w.shelf_block_height, "rows of one block, cells");
  v.leaf("shelf_block_width", w.shelf_block_width, "columns of one block, cells");
  v.leaf("aisle_width", w.aisle_width, "free cells between neighbouring blocks (>= 1)");
  v.leaf("border_width", w.border_width, "free corridor around the blocks, cells (>= 1)");
  v.leaf("pick_stations", w.pick_stations, "pick cells spread over the shelf faces");
  v.leaf("drop_stations", w.drop_stations, "drop cells, alternately on the left and right edge");
  v.leaf("chargers", w.chargers, "charger cells (at most one bay per block)");
  v.leaf("charger_bays", w.charger_bays,
         "true: chargers in bays cut into block corners over the map; false: on the edges");
  v.leaf("charger_bay_shift", w.charger_bay_shift,
         "with bays: block columns each block row's bays move along from the row above's");
  v.leaf("charger_edges", w.charger_edges,
         "without bays, 1: chargers on the top edge; 2: half top, half bottom");
  v.leaf("name", w.name, "map name, as reported in the results");
}

template <class V, Is<MapSource> M>
void fields(V& v, M& m) {
  v.leaf("kind", m.kind, "generated (built-in layout) | movingai (.map) | lorr (LoRR .json)");
  v.leaf("path", m.path, "the .map or .json file for movingai / lorr (relative to the cwd)");
  v.section("warehouse", m.warehouse, "the generated layout (read for kind: generated)");
}

template <class V, Is<RobotClass> C>
void fields(V& v, C& c) {
  v.leaf("name", c.name, "unique name ([A-Za-z0-9_-]), as used by --robot-mix");
  v.leaf("aerial", c.aerial, "drones fly over shelves (no ground conflicts)");
  v.leaf("speed", c.speed, "cells per second", positive);
  v.leaf("payload_capacity", c.payload_capacity, "kg", positive);
  v.leaf("battery_capacity", c.battery_capacity, "J", positive);
  v.leaf("energy_per_cell", c.energy_per_cell, "J per cell moved, unloaded", non_negative);
  v.leaf("energy_per_cell_per_kg", c.energy_per_cell_per_kg, "extra J per cell per kg carried",
         non_negative);
  v.leaf("energy_idle", c.energy_idle, "J per second doing nothing", non_negative);
  v.leaf("energy_per_load", c.energy_per_load, "J per pick-up or drop-off", non_negative);
  v.leaf("charge_rate", c.charge_rate, "J per second on a charger", positive);
  v.leaf("share", c.share, "relative share of the fleet (>= 0)", non_negative);
}

template <class V, Is<TaskParams> T>
void fields(V& v, T& t) {
  v.leaf("count", t.count, "tasks to create (Poisson) or to take from the task file", task_count);
  v.leaf("rate", t.rate, "arrivals per second (Poisson)", positive);
  v.leaf("payload_min", t.payload_min, "kg", non_negative);
  v.leaf("payload_max", t.payload_max, "kg (>= payload_min)", non_negative);
  v.leaf("deadline_min", t.deadline_min, "s after arrival", positive);
  v.leaf("deadline_max", t.deadline_max, "s after arrival (>= deadline_min)", positive);
  v.leaf("priority_min", t.priority_min, "priority P is uniform in (priority_min, 1]", open_unit);
  v.leaf("share_transport", t.share_transport, "relative share of transport tasks", non_negative);
  v.leaf("share_pick", t.share_pick, "relative share of pick tasks", non_negative);
  v.leaf("share_restock", t.share_restock, "relative share of restock tasks", non_negative);
  v.leaf("handling_time", t.handling_time, "s to pick up, and again to drop off", non_negative);
  v.leaf("file", t.file, "LoRR instance whose task file gives the errands (\"\" = Poisson)");
}

template <class V, Is<AuctionParams> A>
void fields(V& v, A& a) {
  v.leaf("r_max", a.r_max, "R_max, cells: bidding radius with no congestion", positive);
  v.leaf("c_max", a.c_max, "C_max: robots within R_max at which R_b reaches 0", positive);
  v.leaf("r_min", a.r_min, "cells: floor of R_b (<= r_max)", non_negative);
  v.leaf("local_radius", a.local_radius, "cells: the bid state's congestion C_i counts robots this close to the bidder",
         non_negative);
  v.leaf("local_c_max", a.local_c_max, "robots within local_radius at which the bid state's C_i reaches 1", positive);
  v.leaf("lambda1", a.lambda1, "battery term of the bid (Eq. 4/9)", non_negative);
  v.leaf("lambda2", a.lambda2, "queue term of the bid", non_negative);
  v.leaf("lambda3", a.lambda3, "priority term of the bid", non_negative);
  v.leaf("bid_window", a.bid_window, "s a task collects bids after announcing", positive);
  v.leaf("backoff_initial", a.backoff_initial, "s before re-announcing when nobody bid", positive);
  v.leaf("backoff_max", a.backoff_max, "s, cap of the doubling backoff (>= backoff_initial)",
         positive);
  v.leaf("max_queue", a.max_queue, "tasks a robot may hold besides its current one");
  v.leaf("battery_reserve", a.battery_reserve, "fraction kept beyond trip + way to a charger",
         unit_fraction);
  v.leaf("crowd_limit", a.crowd_limit,
         "robots within crowd_radius of a task's pickup or drop above which it waits to be "
         "announced; 0 = never");
  v.leaf("crowd_radius", a.crowd_radius, "cells, for crowd_limit", positive);
  v.leaf("crowd_wait", a.crowd_wait,
         "s a task held back by crowd_limit waits before it looks again", positive);
}

template <class V, Is<ReservationParams> R>
void fields(V& v, R& r) {
  v.leaf("enabled", r.enabled, "reserve cells before entering them (false = Phase 1 only)");
  v.leaf("window", r.window, "W: cells reserved ahead of the robot; 0 = the whole path");
  v.leaf("deadlock_handling", r.deadlock_handling,
         "detect and resolve deadlocks (false = reserve only; may stall)");
  v.leaf("probe_delay", r.probe_delay, "ticks blocked before a robot sends a deadlock probe",
         at_least_one);
  v.leaf("delta", r.delta, "cycles longer than this go to the zone's edge server", at_least_two);
  v.leaf("gamma", r.gamma, "backoff of the yielding robot: gamma / P_j s", positive);
  v.leaf("omega1", r.omega1, "Eq. 13 battery weight", non_negative);
  v.leaf("omega2", r.omega2, "Eq. 13 queue weight", non_negative);
  v.leaf("stuck_ticks", r.stuck_ticks, "K: ticks without progress before a livelock report",
         at_least_two);
  v.leaf("zone_size", r.zone_size, "side of a zone, cells; one edge server per zone",
         at_least_four);
  v.leaf("make_way_delay", r.make_way_delay,
         "ticks waiting on an idle holder before asking it to move", at_least_one);
  v.leaf("reroute", r.reroute, "a blocked robot first plans again around the robots it senses");
}

template <class V, Is<FaultParams> P>
void fields(V& v, P& f) {
  v.leaf("heartbeats", f.heartbeats, "robots send heartbeats to their home zone's edge server (failure detection)");
  v.leaf("heartbeat_period", f.heartbeat_period, "s between a robot's heartbeats", positive);
  v.leaf("heartbeat_window", f.heartbeat_window, "W: s without a heartbeat before a robot is declared failed",
         positive);
  v.leaf("adaptive_window", f.adaptive_window,
         "over a lossy radio, widen W until losing all its beats has odds below 1e-6");
  v.leaf("delay_bound", f.delay_bound, "s late on its current job before a robot is declared failed; 0 = never",
         non_negative);
  v.leaf("crash_fraction", f.crash_fraction, "share of the robots that crash", unit_fraction);
  v.leaf("crash_start", f.crash_start, "s, earliest crash", non_negative);
  v.leaf("crash_end", f.crash_end, "s, latest crash (>= crash_start)", non_negative);
  v.leaf("recover_after", f.recover_after, "s after its crash a robot comes back; 0 = never", non_negative);
  v.leaf("drain_fraction", f.drain_fraction, "share of the robots whose battery drops to 2% in the crash window",
         unit_fraction);
}

template <class V, Is<NetworkParams> N>
void fields(V& v, N& n) {
  v.leaf("enabled", n.enabled, "messages travel over the simulated radio (latency, loss, range)");
  v.leaf("latency_min", n.latency_min, "s, the least latency of a message", non_negative);
  v.leaf("latency_max", n.latency_max, "s, the greatest latency (>= latency_min)", non_negative);
  v.leaf("loss", n.loss, "probability a message is lost (per hop)", unit_fraction);
  v.leaf("range", n.range, "R_c, cells; farther messages are relayed by the zone's edge server; 0 = unlimited",
         non_negative);
  v.leaf("timeout_factor", n.timeout_factor, "T_out = timeout_factor * latency_max + timeout_extra", positive);
  v.leaf("timeout_extra", n.timeout_extra, "s, the constant part of T_out", non_negative);
  v.leaf("partition_zone", n.partition_zone, "a zone cut off from the rest for a while; -1 = none",
         Range{-1, inf, false, false});
  v.leaf("partition_start", n.partition_start, "s, when the partition starts", non_negative);
  v.leaf("partition_duration", n.partition_duration, "s, how long it lasts", non_negative);
}

template <class V, Is<SimParams> S>
void fields(V& v, S& s) {
  v.leaf("seed", s.seed, "random seed");
  v.leaf("threads", s.threads, "worker threads; 0 = one per hardware thread", thread_count);
  v.leaf("duration", s.duration, "s of simulated time; 0 = until every task has ended",
         sim_seconds);
  v.leaf("max_duration", s.max_duration, "s, hard horizon when duration is 0",
         Range{0, sim_seconds.hi, true, false});
  v.leaf("battery_low", s.battery_low, "battery fraction below which a robot goes to charge",
         unit_fraction);
  v.leaf("rescue_after", s.rescue_after,
         "s after a robot runs flat that its battery is swapped where it stands (it comes back "
         "full); 0 = never",
         sim_seconds);
  v.leaf("charger_crowd_limit", s.charger_crowd_limit,
         "robots within charger_crowd_radius of a charger above which a robot going to charge "
         "passes it for a farther one; 0 = never");
  v.leaf("charger_crowd_radius", s.charger_crowd_radius, "cells, for charger_crowd_limit",
         positive);
  v.leaf("charger_clearance", s.charger_clearance,
         "cells from every charger that a robot which has charged parks (it falls back to the "
         "nearest plain cell if none is near); 0 = the nearest plain cell");
  v.leaf("dispatch_period", s.dispatch_period, "s between rounds of greedy / optimal", positive);
}

template <class V, Is<FleetConfig> F>
void fields(V& v, F& c) {
  v.section("map", c.map, "where the map comes from");
  v.leaf("robots", c.robots, "robots in the fleet", robot_count);
  v.list("robot_classes", c.classes, "robot kinds, mixed by share (a list replaces the defaults)");
  v.section("tasks", c.tasks, "how tasks arrive");
  v.section("auction", c.auction, "Phase 1: the fast auction");
  v.section("reservation", c.reservation, "Phase 2: cell reservation and deadlocks");
  v.section("faults", c.faults, "Phase 3: heartbeats, failure detection, fault injection");
  v.section("network", c.network, "Phase 3: the simulated radio network");
  v.leaf("allocator", c.allocator,
         "hacfrl (auction) | greedy (nearest idle) | optimal (LEMON) | roundrobin (LoRR 2023)");
  v.section("sim", c.sim, "simulation");
  v.leaf("output", c.output, "results JSON (\"\" = none); wall stats go to <stem>.wall.json");
  v.leaf("trace", c.trace, "JSON Lines trace of every tick (\"\" = none)");
  v.leaf("series", c.series, "per-tick CSV series (\"\" = none)");
}

std::string join_path(std::string_view prefix, std::string_view key) {
  if (prefix.empty()) return std::string(key);
  return std::string(prefix) + "." + std::string(key);
}

std::string element_path(std::string_view list, std::size_t i) {
  return std::string(list) + "[" + std::to_string(i) + "]";
}

// ---------------------------------------------------------------------------------------------
// Parser: YAML -> FleetConfig, keeping every value's position.

struct Position {
  std::size_t line = 0;  ///< 1-based; 0 = unknown
  std::size_t column = 0;
};

Position position_of(const YAML::Mark& m) {
  if (m.is_null() || m.line < 0 || m.column < 0) return {};
  return {static_cast<std::size_t>(m.line) + 1, static_cast<std::size_t>(m.column) + 1};
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// What a node holds, for "expected X, got Y".
std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar:
      if (n.Tag() == "?") return quote(n.Scalar());
      return "the string " + quote(n.Scalar()) + " (numbers and booleans are written unquoted)";
    case YAML::NodeType::Undefined:
      break;
  }
  return "an undefined value";
}

bool is_plain_scalar(const YAML::Node& n) {
  return n.IsScalar() && n.Tag() == "?";
}

std::expected<void, std::string> convert(const YAML::Node& n, double& out) {
  if (!is_plain_scalar(n)) return std::unexpected("expected a number, got " + describe(n));
  std::string_view s = n.Scalar();
  if (s.starts_with('+')) s.remove_prefix(1);
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec == std::errc::result_out_of_range)
    return std::unexpected(quote(n.Scalar()) + " is out of the range of a double");
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size())
    return std::unexpected("expected a number, got " + describe(n));
  if (!std::isfinite(v)) return std::unexpected("expected a finite number, got " + describe(n));
  out = v;
  return {};
}

std::expected<void, std::string> convert(const YAML::Node& n, bool& out) {
  if (is_plain_scalar(n)) {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") {
      out = true;
      return {};
    }
    if (s == "false" || s == "False" || s == "FALSE") {
      out = false;
      return {};
    }
  }
  return std::unexpected("expected true or false, got " + describe(n));
}

template <std::integral T>
std::expected<void, std::string> convert(const YAML::Node& n, T& out) {
  if (!is_plain_scalar(n)) return std::unexpected("expected a whole number, got " + describe(n));
  std::string_view s = n.Scalar();
  if (s.starts_with('+')) s.remove_prefix(1);
  T v{};
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec == std::errc{} && r.ptr == s.data() + s.size()) {
    out = v;
    return {};
  }
  if (std::is_unsigned_v<T> && s.starts_with('-') && looks_like_number(s))
    return std::unexpected("must not be negative, is " + n.Scalar());
  if (r.ec == std::errc::result_out_of_range)
    return std::unexpected(n.Scalar() + " is out of range (" +
                           std::to_string(std::numeric_limits<T>::min()) + " to " +
                           std::to_string(std::numeric_limits<T>::max()) + ")");
  return std::unexpected("expected a whole number, got " + describe(n));
}

std::expected<void, std::string> convert(const YAML::Node& n, std::string& out) {
  if (n.IsNull()) {
    out.clear();
    return {};
  }
  if (!n.IsScalar()) return std::unexpected("expected a string, got " + describe(n));
  out = n.Scalar();
  return {};
}

template <class E>
requires std::is_enum_v<E> std::expected<void, std::string> convert(const YAML::Node& n, E& out) {
  if (n.IsScalar())
    if (auto e = enum_from_name<E>(n.Scalar())) {
      out = *e;
      return {};
    }
  return std::unexpected("expected " + enum_choices<E>() + ", got " + describe(n));
}

class Parser {
 public:
  /// `with_positions`: false for values that come from no file (--set).
  Parser(std::string file, bool with_positions)
      : file_(std::move(file)), with_positions_(with_positions) {}

  /// Reads the keys of mapping `node` into `obj`; `path` is its dotted path ("" for the root).
  template <class S>
  void read_map(const YAML::Node& node, const std::string& path, S& obj) {
    if (!node.IsDefined() || node.IsNull()) return;  // an empty section keeps the defaults
    if (!node.IsMap()) {
      error(path, position_of(node.Mark()), "expected a mapping of keys, got " + describe(node));
      return;
    }
    Frame saved = std::exchange(frame_, Frame{&node, path, {}});
    fields(*this, obj);
    check_keys();
    frame_ = std::move(saved);
  }

  template <class T>
  void leaf(std::string_view key, T& member, std::string_view /*doc*/, Range = any_value) {
    const auto entry = find(key);
    if (!entry) return;
    const std::string path = join_path(frame_.path, key);
    const Position at = value_position(*entry);
    positions_[path] = at;
    if (auto ok = convert(entry->second, member); !ok) error(path, at, ok.error());
  }

  template <class S>
  void section(std::string_view key, S& s, std::string_view /*doc*/) {
    const auto entry = find(key);
    if (!entry) return;
    const std::string path = join_path(frame_.path, key);
    positions_[path] = position_of(entry->first.Mark());
    read_map(entry->second, path, s);
  }

  void list(std::string_view key, std::vector<RobotClass>& classes, std::string_view /*doc*/) {
    const auto entry = find(key);
    if (!entry) return;
    const std::string path = join_path(frame_.path, key);
    positions_[path] = position_of(entry->first.Mark());
    const YAML::Node& seq = entry->second;
    if (!seq.IsSequence()) {
      error(path, value_position(*entry), "expected a list of robot classes, got " + describe(seq));
      return;
    }
    std::vector<RobotClass> parsed;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const std::string item = element_path(path, i);
      positions_[item] = position_of(seq[i].Mark());
      RobotClass c{};
      if (seq[i].IsNull()) error(item, positions_[item], "expected a mapping of keys, got nothing");
      read_map(seq[i], item, c);
      parsed.push_back(std::move(c));
    }
    classes = std::move(parsed);
  }

  /// The first error in file order, if any.
  std::optional<ConfigError> first_error() const {
    if (errors_.empty()) return std::nullopt;
    return *std::min_element(errors_.begin(), errors_.end(), [](const auto& a, const auto& b) {
      return std::pair(a.line, a.column) < std::pair(b.line, b.column);
    });
  }

  /// Where `field`, or failing that its nearest enclosing key, was written.
  Position position(std::string field) const {
    while (!field.empty()) {
      if (auto it = positions_.find(field); it != positions_.end()) return it->second;
      const auto cut = field.find_last_of(".[");
      if (cut == std::string::npos) break;
      field.resize(cut);
    }
    return {};
  }

  void error(std::string field, Position at, std::string what) {
    if (!with_positions_) at = {};
    errors_.push_back(ConfigError{file_, at.line, at.column, std::move(field), std::move(what)});
  }

 private:
  using Entry = std::pair<YAML::Node, YAML::Node>;  // key, value

  // Nodes are held by pointer: assigning a YAML::Node rebinds the node it referred to.
  struct Frame {
    const YAML::Node* node = nullptr;
    std::string path;
    std::vector<std::string_view> known;  ///< keys the schema has at this level
  };

  /// The entry for `key` in the current mapping (the first, if written twice).
  std::optional<Entry> find(std::string_view key) {
    frame_.known.push_back(key);
    for (auto it = frame_.node->begin(); it != frame_.node->end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == key) return Entry{it->first, it->second};
    return std::nullopt;
  }

  /// The value's position; the key's when the value is empty (yaml-cpp then marks the next
  /// line).
  static Position value_position(const Entry& e) {
    return position_of(e.second.IsNull() ? e.first.Mark() : e.second.Mark());
  }

  /// Unknown, duplicate and non-scalar keys of the current mapping.
  void check_keys() {
    std::map<std::string, Position> seen;
    const std::string where = frame_.path.empty() ? "at the top level" : "in " + frame_.path;
    for (auto it = frame_.node->begin(); it != frame_.node->end(); ++it) {
      const Position at = position_of(it->first.Mark());
      if (!it->first.IsScalar()) {
        error(frame_.path, at, "a key must be a plain name, got " + describe(it->first));
        continue;
      }
      const std::string& key = it->first.Scalar();
      const std::string path = join_path(frame_.path, key);
      if (auto [prev, fresh] = seen.emplace(key, at); !fresh) {
        error(path, at,
              "duplicate key (first written on line " + std::to_string(prev->second.line) + ")");
        continue;
      }
      if (std::find(frame_.known.begin(), frame_.known.end(), key) != frame_.known.end()) continue;
      std::string what = "unknown key " + quote(key) + " " + where;
      std::string_view best;
      std::size_t best_d = std::numeric_limits<std::size_t>::max();
      for (std::string_view k : frame_.known)
        if (const std::size_t d = edit_distance(key, k); d < best_d) {
          best_d = d;
          best = k;
        }
      if (!best.empty() && best_d <= std::max<std::size_t>(2, key.size() / 3))
        what += "; did you mean " + quote(best) + "?";
      else {
        what += "; the keys here are ";
        for (std::size_t i = 0; i < frame_.known.size(); ++i)
          what += (i ? ", " : "") + std::string(frame_.known[i]);
      }
      error(path, at, std::move(what));
    }
  }

  std::string file_;
  bool with_positions_;
  Frame frame_;
  std::vector<ConfigError> errors_;
  std::map<std::string, Position> positions_;
};

// ---------------------------------------------------------------------------------------------
// Dumper: FleetConfig -> YAML text with aligned comments.

class Dumper {
 public:
  template <class T>
  void leaf(std::string_view key, const T& member, std::string_view doc, Range = any_value) {
    line(std::string(key) + ": " + value_text(member), doc);
  }

  template <class S>
  void section(std::string_view key, const S& s, std::string_view doc) {
    line(std::string(key) + ":", doc);
    ++depth_;
    fields(*this, s);
    --depth_;
  }

  void list(std::string_view key, const std::vector<RobotClass>& classes, std::string_view doc) {
    if (classes.empty()) {
      line(std::string(key) + ": []", doc);
      return;
    }
    line(std::string(key) + ":", doc);
    depth_ += 2;  // "  - name: ..." then "    speed: ..."
    for (std::size_t i = 0; i < classes.size(); ++i) {
      dash_ = true;
      comments_ = i == 0;  // the first entry explains the keys
      fields(*this, classes[i]);
    }
    comments_ = true;
    depth_ -= 2;
  }

  std::string text() const {
    constexpr std::size_t max_comment_column = 44;
    std::size_t column = 0;
    for (const auto& [code, doc] : lines_)
      if (!doc.empty() && code.size() <= max_comment_column) column = std::max(column, code.size());
    std::string out =
        "# hacfrl run configuration: every key with its default (docs/config.md).\n"
        "# Units: cells, seconds, kilograms, joules. Keys left out keep their defaults; unknown\n"
        "# keys are errors. Command-line options override this file.\n";
    for (const auto& [code, doc] : lines_) {
      out += code;
      if (!doc.empty()) {
        out.append(code.size() < column ? column - code.size() : 0, ' ');
        out += "  # ";
        out += doc;
      }
      out += '\n';
    }
    return out;
  }

 private:
  void line(std::string code, std::string_view doc) {
    std::string indent(2 * static_cast<std::size_t>(depth_), ' ');
    if (dash_) {
      indent.replace(indent.size() - 2, 2, "- ");
      dash_ = false;
    }
    lines_.emplace_back(indent + code, comments_ ? std::string(doc) : std::string());
  }

  int depth_ = 0;
  bool dash_ = false;
  bool comments_ = true;
  std::vector<std::pair<std::string, std::string>> lines_;
};

// ---------------------------------------------------------------------------------------------
// RangeChecker: every numeric leaf within its Range.

class RangeChecker {
 public:
  template <class T>
  void leaf(std::string_view key, const T& member, std::string_view /*doc*/, Range r = any_value) {
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      if (error_) return;
      const double v = static_cast<double>(member);
      if (!std::isfinite(v))
        fail(key, "must be a finite number, is " + number_text(v));
      else if (!r.contains(v))
        fail(key, r.rule(v) + ", is " + value_text(member));
    } else if constexpr (std::is_enum_v<T>) {
      if (!error_ && !is_known(member))
        fail(key, "is not one of " + enum_choices<T>() + " (value " +
                      std::to_string(static_cast<int>(member)) + ")");
    }
  }

  template <class S>
  void section(std::string_view key, const S& s, std::string_view /*doc*/) {
    const std::string saved = std::exchange(path_, join_path(path_, key));
    fields(*this, s);
    path_ = saved;
  }

  void list(std::string_view key, const std::vector<RobotClass>& classes, std::string_view) {
    const std::string list_path = join_path(path_, key);
    for (std::size_t i = 0; i < classes.size(); ++i) {
      const std::string saved = std::exchange(path_, element_path(list_path, i));
      fields(*this, classes[i]);
      path_ = saved;
    }
  }

  std::optional<ConfigError> error_;

 private:
  void fail(std::string_view key, std::string what) {
    error_ = ConfigError{{}, 0, 0, join_path(path_, key), std::move(what)};
  }
  std::string path_;
};

// ---------------------------------------------------------------------------------------------
// KeyLister: every leaf with its doc and default.

class KeyLister {
 public:
  template <class T>
  void leaf(std::string_view key, const T& member, std::string_view doc, Range = any_value) {
    keys_.push_back({join_path(path_, key), std::string(doc), value_text(member)});
  }
  template <class S>
  void section(std::string_view key, const S& s, std::string_view) {
    const std::string saved = std::exchange(path_, join_path(path_, key));
    fields(*this, s);
    path_ = saved;
  }
  void list(std::string_view key, const std::vector<RobotClass>&, std::string_view) {
    const std::string saved = std::exchange(path_, join_path(path_, key) + "[]");
    const RobotClass defaults{};  // what a class entry's missing keys default to
    fields(*this, defaults);
    path_ = saved;
  }
  std::vector<ConfigKey> keys_;

 private:
  std::string path_;
};

ConfigError invalid(std::string field, std::string what) {
  return ConfigError{{}, 0, 0, std::move(field), std::move(what)};
}

/// The relations between fields that single ranges cannot express.
std::expected<void, ConfigError> check_relations(const FleetConfig& c) {
  // Map.
  switch (c.map.kind) {
    case MapSource::Kind::generated:
      if (!c.map.path.empty())
        return std::unexpected(
            invalid("map.path",
                    "is set but map.kind is generated; set map.kind to movingai or lorr "
                    "(or remove map.path)"));
      if (auto ok = mapping::validate_warehouse_params(c.map.warehouse); !ok)
        return std::unexpected(invalid("map.warehouse." + ok.error().field, ok.error().what));
      if (c.map.warehouse.name.empty())
        return std::unexpected(invalid("map.warehouse.name", "must not be empty"));
      break;
    case MapSource::Kind::movingai:
    case MapSource::Kind::lorr:
      if (c.map.path.empty())
        return std::unexpected(invalid(
            "map.path",
            "is empty; map.kind " + std::string(map_kind_name(c.map.kind)) + " needs a file"));
      break;
  }

  // Robot classes.
  if (c.classes.empty())
    return std::unexpected(invalid("robot_classes", "needs at least one robot class"));
  double share_sum = 0;
  double max_capacity = 0;
  for (std::size_t i = 0; i < c.classes.size(); ++i) {
    const RobotClass& rc = c.classes[i];
    const std::string field = element_path("robot_classes", i) + ".name";
    if (rc.name.empty()) return std::unexpected(invalid(field, "must not be empty"));
    if (!std::all_of(rc.name.begin(), rc.name.end(),
                     [](unsigned char ch) { return std::isalnum(ch) || ch == '_' || ch == '-'; }))
      return std::unexpected(
          invalid(field, quote(rc.name) + " may hold only letters, digits, '_' and '-'"));
    for (std::size_t j = 0; j < i; ++j)
      if (c.classes[j].name == rc.name)
        return std::unexpected(invalid(
            field, quote(rc.name) + " is already the name of " + element_path("robot_classes", j)));
    share_sum += rc.share;
    if (rc.share > 0) max_capacity = std::max(max_capacity, rc.payload_capacity);
  }
  if (!(share_sum > 0))
    return std::unexpected(
        invalid("robot_classes", "the shares sum to 0; give at least one class a positive share"));
  if (!std::isfinite(share_sum))
    return std::unexpected(invalid("robot_classes",
                                   "the shares sum to more than a double holds; shares are "
                                   "relative: scale them down"));
  // A tick is the time the fastest class takes for a cell; slower classes move every n ticks.
  double fastest = 0, slowest = inf;
  std::size_t slowest_index = 0;
  for (std::size_t i = 0; i < c.classes.size(); ++i) {
    fastest = std::max(fastest, c.classes[i].speed);
    if (c.classes[i].speed < slowest) {
      slowest = c.classes[i].speed;
      slowest_index = i;
    }
  }
  if (fastest / slowest > 1000)
    return std::unexpected(invalid(
        element_path("robot_classes", slowest_index) + ".speed",
        number_text(slowest) + " cells/s is more than 1000 times slower than the fastest class (" +
            number_text(fastest) + "), which sets the tick"));
  const double horizon = c.sim.horizon();
  const std::string horizon_field = c.sim.duration > 0 ? "sim.duration" : "sim.max_duration";
  if (horizon * fastest > 1e9)
    return std::unexpected(
        invalid(horizon_field, number_text(horizon) + " s is " + number_text(horizon * fastest) +
                                   " ticks of " + number_text(1 / fastest) +
                                   " s (the fastest class's time per cell); at most 1e9 ticks"));
  if (horizon * fastest < 1)
    return std::unexpected(invalid(
        horizon_field, number_text(horizon) + " s is shorter than one tick (" +
                           number_text(1 / fastest) + " s, the fastest class's time per cell)"));

  // Tasks.
  const TaskParams& t = c.tasks;
  if (t.payload_max < t.payload_min)
    return std::unexpected(invalid("tasks.payload_max", "is " + number_text(t.payload_max) +
                                                            ", less than tasks.payload_min (" +
                                                            number_text(t.payload_min) + ")"));
  if (t.payload_min > max_capacity)
    return std::unexpected(invalid(
        "tasks.payload_min", number_text(t.payload_min) +
                                 " kg is more than any robot class in the mix carries (at most " +
                                 number_text(max_capacity) + " kg): no task could be delivered"));
  if (t.deadline_max < t.deadline_min)
    return std::unexpected(invalid("tasks.deadline_max", "is " + number_text(t.deadline_max) +
                                                             ", less than tasks.deadline_min (" +
                                                             number_text(t.deadline_min) + ")"));
  if (!std::isfinite(t.share_transport + t.share_pick + t.share_restock))
    return std::unexpected(
        invalid("tasks",
                "share_transport + share_pick + share_restock is more than a double "
                "holds; shares are relative: scale them down"));
  if (!(t.share_transport + t.share_pick + t.share_restock > 0))
    return std::unexpected(invalid(
        "tasks", "share_transport + share_pick + share_restock is 0; one must be positive"));

  // Auction.
  const AuctionParams& a = c.auction;
  if (a.r_min > a.r_max)
    return std::unexpected(invalid(
        "auction.r_min",
        "is " + number_text(a.r_min) + ", more than auction.r_max (" + number_text(a.r_max) + ")"));
  if (a.backoff_max < a.backoff_initial)
    return std::unexpected(
        invalid("auction.backoff_max", "is " + number_text(a.backoff_max) +
                                           ", less than auction.backoff_initial (" +
                                           number_text(a.backoff_initial) + ")"));

  // Faults.
  const FaultParams& f = c.faults;
  if (f.crash_end < f.crash_start)
    return std::unexpected(invalid("faults.crash_end", "is " + number_text(f.crash_end) +
                                                           ", less than faults.crash_start (" +
                                                           number_text(f.crash_start) + ")"));
  if (f.heartbeat_window < f.heartbeat_period)
    return std::unexpected(invalid("faults.heartbeat_window",
                                   "is " + number_text(f.heartbeat_window) +
                                       ", less than one heartbeat period (faults.heartbeat_period " +
                                       number_text(f.heartbeat_period) + "): every robot would be declared failed"));

  if (c.network.latency_max < c.network.latency_min)
    return std::unexpected(invalid("network.latency_max", "is " + number_text(c.network.latency_max) +
                                                              ", less than network.latency_min (" +
                                                              number_text(c.network.latency_min) + ")"));

  // Allocator.
  if (c.allocator == AllocatorKind::roundrobin && c.map.kind != MapSource::Kind::lorr &&
      c.tasks.file.empty())
    return std::unexpected(invalid(
        "allocator",
        "roundrobin deals out the errands of a League of Robot Runners instance (robot i gets "
        "tasks i, i + n, ...); it needs map.kind: lorr (with map.path) or tasks.file"));

  // Output files must not overwrite the run's inputs, nor each other.
  const std::vector<OutputFile> outputs = output_files(c);
  const InputFile inputs[] = {{"the run's map.path", c.map.path},
                              {"the run's tasks.file", c.tasks.file}};
  if (const auto hit = overwritten_input(outputs, inputs)) {
    const auto& [i, j] = *hit;
    return std::unexpected(invalid(outputs[i].by, quote(outputs[i].path.string()) + " is " +
                                                      inputs[j].what +
                                                      ": writing it would destroy it"));
  }
  if (const auto clash = clashing_outputs(outputs)) {
    const auto& [i, j] = *clash;
    return std::unexpected(invalid(outputs[i].by, quote(outputs[i].path.string()) + " is also where " +
                                                      outputs[j].by + " is written"));
  }
  return {};
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::string ConfigError::message() const {
  std::string m = file;
  if (line > 0) {
    m += ':';
    m += std::to_string(line);
    if (column > 0) {
      m += ':';
      m += std::to_string(column);
    }
  }
  if (!m.empty()) m += ": ";
  if (!field.empty()) {
    m += field;
    m += ": ";
  }
  m += what;
  return m;
}

std::string_view map_kind_name(MapSource::Kind kind) {
  switch (kind) {
    case MapSource::Kind::generated:
      return "generated";
    case MapSource::Kind::movingai:
      return "movingai";
    case MapSource::Kind::lorr:
      return "lorr";
  }
  return "unknown";
}

std::optional<MapSource::Kind> map_kind_from_name(std::string_view name) {
  return enum_from_name<MapSource::Kind>(name);
}

std::optional<AllocatorKind> allocator_from_name(std::string_view name) {
  return enum_from_name<AllocatorKind>(name);
}

std::optional<MapSource::Kind> map_kind_from_extension(const std::filesystem::path& file) {
  std::filesystem::path p = file;
  if (p.extension() == ".gz") p = p.stem();
  if (p.extension() == ".map") return MapSource::Kind::movingai;
  if (p.extension() == ".json" && file.extension() != ".gz") return MapSource::Kind::lorr;
  return std::nullopt;
}

std::expected<FleetConfig, ConfigError> parse_config_yaml(std::string_view text,
                                                          std::string source_name) {
  try {
    std::vector<YAML::Node> docs;
    try {
      docs = YAML::LoadAll(std::string(text));
    } catch (const YAML::DeepRecursion& e) {
      const Position at = position_of(e.mark);
      return std::unexpected(
          ConfigError{source_name,
                      at.line,
                      at.column,
                      {},
                      "YAML nested more than 2000 levels deep (yaml-cpp's limit; a configuration "
                      "needs 4)"});
    } catch (const YAML::Exception& e) {
      const Position at = position_of(e.mark);
      return std::unexpected(
          ConfigError{source_name, at.line, at.column, {}, "YAML syntax error: " + e.msg});
    }
    if (docs.size() > 1) {
      const Position at = position_of(docs[1].Mark());
      return std::unexpected(ConfigError{
          source_name,
          at.line,
          at.column,
          {},
          "holds " + std::to_string(docs.size()) + " YAML documents; a configuration is one"});
    }
    FleetConfig cfg;
    Parser parser(source_name, true);
    if (!docs.empty()) parser.read_map(docs[0], "", cfg);
    if (auto e = parser.first_error()) return std::unexpected(std::move(*e));
    if (auto ok = validate_config(cfg); !ok) {
      ConfigError e = std::move(ok.error());
      const Position at = parser.position(e.field);
      e.file = source_name;
      e.line = at.line;
      e.column = at.column;
      return std::unexpected(std::move(e));
    }
    return cfg;
  } catch (const std::exception& e) {  // yaml-cpp throws on misuse; none may escape
    return std::unexpected(
        ConfigError{source_name, 0, 0, {}, std::string("cannot read: ") + e.what()});
  }
}

std::expected<FleetConfig, ConfigError> load_config_yaml(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    return std::unexpected(ConfigError{file.string(), 0, 0, {}, "is a directory, not a file"});
  if (std::filesystem::exists(file, ec) && !std::filesystem::is_regular_file(file, ec))
    return std::unexpected(ConfigError{file.string(), 0, 0, {}, "is not a regular file"});
  // A configuration is a few kB; a huge one would take minutes and gigabytes to parse.
  constexpr std::uintmax_t max_bytes = 4u << 20;
  if (const auto size = std::filesystem::file_size(file, ec); !ec && size > max_bytes)
    return std::unexpected(ConfigError{file.string(), 0, 0, {},
                                       "is " + std::to_string(size >> 20) + " MiB; a configuration may have at most " +
                                           std::to_string(max_bytes >> 20) + " MiB"});
  std::ifstream in(file, std::ios::binary);
  if (!in)
    return std::unexpected(
        ConfigError{file.string(),
                    0,
                    0,
                    {},
                    std::filesystem::exists(file, ec) ? "cannot be read" : "does not exist"});
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return std::unexpected(ConfigError{file.string(), 0, 0, {}, "cannot be read"});
  return parse_config_yaml(text.str(), file.string());
}

std::string dump_config_yaml(const FleetConfig& cfg) {
  Dumper d;
  fields(d, cfg);
  return d.text();
}

std::vector<OutputFile> output_files(const FleetConfig& cfg) {
  std::vector<OutputFile> files;
  if (!cfg.output.empty()) {
    files.push_back({"output", cfg.output});
    files.push_back({"output", wall_stats_path(cfg.output)});
  }
  if (!cfg.trace.empty()) files.push_back({"trace", cfg.trace});
  if (!cfg.series.empty()) files.push_back({"series", cfg.series});
  return files;
}

std::expected<void, ConfigError> validate_config(const FleetConfig& cfg) {
  RangeChecker ranges;
  fields(ranges, cfg);
  if (ranges.error_) return std::unexpected(std::move(*ranges.error_));
  return check_relations(cfg);
}

std::vector<ConfigKey> config_keys() {
  KeyLister lister;
  const FleetConfig defaults;
  fields(lister, defaults);
  return std::move(lister.keys_);
}

std::expected<void, ConfigError> apply_config_override(FleetConfig& cfg,
                                                       std::string_view assignment) {
  const std::string source = "--set";
  auto fail = [&](std::string field, std::string what) {
    return std::unexpected(ConfigError{source, 0, 0, std::move(field), std::move(what)});
  };
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos)
    return fail({}, "expected key=value, e.g. auction.lambda1=0.7, got " + quote(assignment));
  const std::string key(trim(assignment.substr(0, eq)));
  const std::string text(trim(assignment.substr(eq + 1)));
  if (key.empty()) return fail({}, "no key before '=' in " + quote(assignment));

  try {
    YAML::Node value;
    try {
      value = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      return fail(key, "the value " + quote(text) + " is not valid YAML: " + e.msg);
    }
    std::vector<std::string> segments;
    for (std::size_t start = 0;;) {
      const auto dot = key.find('.', start);
      segments.push_back(key.substr(start, dot == std::string::npos ? dot : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    if (std::any_of(segments.begin(), segments.end(), [](const auto& s) { return s.empty(); }))
      return fail(key, "is not a dotted key path");

    // The key as a nested mapping holding the value, e.g. {auction: {lambda1: 0.7}}, read by
    // the file parser onto the current values.
    auto nest = [&](std::size_t from) {
      YAML::Node n = value;
      for (std::size_t i = segments.size(); i-- > from;) {
        YAML::Node m(YAML::NodeType::Map);
        m[segments[i]] = n;
        n.reset(m);
      }
      return n;
    };

    Parser parser(source, false);
    const std::string& head = segments.front();
    if (head.starts_with("robot_classes")) {
      const std::string_view rest = std::string_view(head).substr(13);
      std::size_t index = 0;
      const char* first = rest.data() + 1;
      const char* last = rest.data() + rest.size() - 1;
      std::from_chars_result parsed{};
      const bool indexed = rest.size() >= 3 && rest.front() == '[' && rest.back() == ']' &&
                           (parsed = std::from_chars(first, last, index)).ptr == last;
      if (indexed && parsed.ec == std::errc::result_out_of_range)
        return fail(head, "there are " + std::to_string(cfg.classes.size()) + " robot classes");
      if (!indexed || segments.size() < 2)
        return fail(key, "set a class's key as robot_classes[i].key, e.g. robot_classes[0].speed");
      if (index >= cfg.classes.size())
        return fail(head, "there are " + std::to_string(cfg.classes.size()) +
                              " robot classes (robot_classes[0] to robot_classes[" +
                              std::to_string(cfg.classes.size() - 1) + "])");
      parser.read_map(nest(1), element_path("robot_classes", index), cfg.classes[index]);
    } else {
      parser.read_map(nest(0), "", cfg);
    }
    if (auto e = parser.first_error()) return std::unexpected(std::move(*e));
    return {};
  } catch (const std::exception& e) {
    return fail(key, std::string("cannot apply: ") + e.what());
  }
}

std::expected<void, ConfigError> apply_robot_mix(FleetConfig& cfg, std::string_view mix) {
  auto fail = [](std::string what) {
    return std::unexpected(ConfigError{{}, 0, 0, "robot_classes", std::move(what)});
  };
  std::string known;
  for (const RobotClass& c : cfg.classes) known += (known.empty() ? "" : ", ") + c.name;
  std::vector<double> shares(cfg.classes.size(), 0.0);
  std::vector<bool> named(cfg.classes.size(), false);
  if (trim(mix).empty()) return fail("the mix is empty; expected name:share,... e.g. agv:1");
  for (std::size_t start = 0; start <= mix.size();) {
    const auto comma = std::min(mix.find(',', start), mix.size());
    const std::string_view item = trim(mix.substr(start, comma - start));
    start = comma + 1;
    const auto colon = item.find(':');
    if (colon == std::string_view::npos) return fail("expected name:share, got " + quote(item));
    const std::string_view name = trim(item.substr(0, colon));
    std::string_view share = trim(item.substr(colon + 1));
    const auto it = std::find_if(cfg.classes.begin(), cfg.classes.end(),
                                 [&](const RobotClass& c) { return c.name == name; });
    if (it == cfg.classes.end())
      return fail("no robot class is named " + quote(name) + "; the classes are " + known);
    const auto i = static_cast<std::size_t>(it - cfg.classes.begin());
    if (named[i]) return fail(quote(name) + " is named twice");
    named[i] = true;
    if (share.starts_with('+')) share.remove_prefix(1);
    double v = 0;
    const auto r = std::from_chars(share.data(), share.data() + share.size(), v);
    if (r.ec != std::errc{} || r.ptr != share.data() + share.size() || !std::isfinite(v) || v < 0)
      return fail("the share of " + quote(name) + " must be a number >= 0, got " + quote(share));
    shares[i] = v;
  }
  double sum = 0;
  for (double s : shares) sum += s;
  if (!(sum > 0)) return fail("the shares sum to 0; give at least one class a positive share");
  for (std::size_t i = 0; i < shares.size(); ++i) cfg.classes[i].share = shares[i];
  return {};
}

}  // namespace hac::fleet
