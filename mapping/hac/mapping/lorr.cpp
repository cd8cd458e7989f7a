#include "hac/mapping/lorr.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>
#include <utility>
#include <vector>

#include "hac/mapping/movingai.hpp"
#include "hac/mapping/text_file.hpp"

namespace hac::mapping {
namespace {

constexpr std::string_view version_2024_line = "# version for LoRR 2024";

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

bool is_blank(std::string_view s) {
  return s.find_first_not_of(" \t\r\n\f\v") == std::string_view::npos;
}

bool is_comment(std::string_view line) {
  const auto b = line.find_first_not_of(" \t");
  return b != std::string_view::npos && line[b] == '#';
}

std::string quote(std::string_view s) {
  std::string q{"'"};
  q.append(s.substr(0, 40));
  if (s.size() > 40) q += "...";
  return q + "'";
}

/// 1-based line of byte offset `pos` in `text`.
std::size_t line_at(std::string_view text, std::size_t pos) {
  pos = std::min(pos, text.size());
  return 1 + static_cast<std::size_t>(
                 std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

/// 1-based line where `"key"` first appears in the json text (`nth` = 2: appears again), 0
/// when it does not.
std::size_t line_of_key(std::string_view text, std::string_view key, int nth = 1) {
  std::string quoted;
  quoted.reserve(key.size() + 2);
  quoted.push_back('"');
  quoted.append(key);
  quoted.push_back('"');
  auto pos = text.find(quoted);
  for (int i = 1; i < nth && pos != std::string_view::npos; ++i) pos = text.find(quoted, pos + 1);
  return pos == std::string_view::npos ? 0 : line_at(text, pos);
}

/// The json's fields, checked for presence and type.
struct InstanceJson {
  std::string map_file;
  std::string agent_file;
  std::string task_file;
  std::int32_t team_size = 0;
  double num_tasks_reveal = 1.0;
  std::optional<std::string> task_assignment_strategy;
  bool says_2024 = false;
};

std::expected<InstanceJson, LoadError> parse_json(std::string_view text, const std::string& file) {
  auto fail = [&](std::string_view key, std::string what) {
    return std::unexpected(LoadError{LoadErrc::bad_json, file, line_of_key(text, key),
                                     std::string(key), std::move(what)});
  };
  nlohmann::json j;
  // A key given twice: nlohmann keeps the last silently, which of the two was meant is unknown.
  std::vector<std::vector<std::string>> keys;  // per open object, its keys so far
  std::string twice;
  auto see = [&](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) keys.emplace_back();
    if (event == E::object_end && !keys.empty()) keys.pop_back();
    if (event == E::key && !keys.empty()) {
      const std::string& k = parsed.get_ref<const std::string&>();
      if (twice.empty() &&
          std::find(keys.back().begin(), keys.back().end(), k) != keys.back().end())
        twice = k;
      keys.back().push_back(k);
    }
    return true;
  };
  try {
    j = nlohmann::json::parse(text, see);
  } catch (const nlohmann::json::parse_error& e) {
    return std::unexpected(LoadError{
        LoadErrc::bad_json, file, line_at(text, e.byte == 0 ? 0 : e.byte - 1), "json", e.what()});
  } catch (const std::exception& e) {
    return std::unexpected(LoadError{LoadErrc::bad_json, file, 0, "json", e.what()});
  }
  if (!j.is_object()) return fail("json", "the top level must be an object");
  if (!twice.empty())
    return std::unexpected(LoadError{LoadErrc::bad_json, file, line_of_key(text, twice, 2), twice,
                                     "given twice in one object (which one is meant?)"});

  InstanceJson out;
  auto string_field = [&](std::string_view key,
                          std::string& into) -> std::expected<void, LoadError> {
    const auto it = j.find(key);
    if (it == j.end()) return fail(key, "missing (a path relative to the json)");
    if (!it->is_string() || it->get_ref<const std::string&>().empty())
      return fail(key, "expected a non-empty string, found " + it->dump());
    if (it->get_ref<const std::string&>().find('\0') != std::string::npos)
      return fail(key, "a path with a NUL character in it: " + it->dump());
    into = it->get<std::string>();
    return {};
  };
  if (auto r = string_field("mapFile", out.map_file); !r) return std::unexpected(r.error());
  if (auto r = string_field("agentFile", out.agent_file); !r) return std::unexpected(r.error());
  if (auto r = string_field("taskFile", out.task_file); !r) return std::unexpected(r.error());

  const auto team = j.find("teamSize");
  if (team == j.end()) return fail("teamSize", "missing (the number of agents)");
  // nlohmann keeps non-negative integers unsigned: read those as such so 2^64 - 1 is not -1.
  const std::int64_t team_size = !team->is_number_integer() ? 0
                                 : team->is_number_unsigned()
                                     ? static_cast<std::int64_t>(std::min<std::uint64_t>(
                                           team->get<std::uint64_t>(), 1ull << 40))
                                     : team->get<std::int64_t>();
  if (team_size <= 0 || team_size > std::numeric_limits<std::int32_t>::max())
    return fail("teamSize", "expected a positive integer below 2^31, found " + team->dump());
  out.team_size = static_cast<std::int32_t>(team_size);

  if (const auto it = j.find("numTasksReveal"); it != j.end()) {
    if (!it->is_number() || !std::isfinite(it->get<double>()) || it->get<double>() <= 0.0)
      return fail("numTasksReveal", "expected a positive number, found " + it->dump());
    out.num_tasks_reveal = it->get<double>();
  }
  if (const auto it = j.find("taskAssignmentStrategy"); it != j.end()) {
    if (!it->is_string())
      return fail("taskAssignmentStrategy", "expected a string, found " + it->dump());
    out.task_assignment_strategy = it->get<std::string>();
  }
  if (const auto it = j.find("version"); it != j.end()) {
    if (!it->is_string()) return fail("version", "expected a string, found " + it->dump());
    out.says_2024 = it->get_ref<const std::string&>().find("2024") != std::string::npos;
  }
  return out;
}

/// Reads an agents or tasks file: '#' comments, a count, then entries of locations.
class ListFile {
 public:
  ListFile(const TextFile& file, const GridMap& map)
      : reader_(file.text), file_(file.path.string()), map_(map) {}

  /// Skips the leading '#' lines (noting a 2024 version line) and reads the count line.
  std::expected<std::size_t, LoadError> count() {
    std::optional<std::string_view> line;
    while ((line = reader_.next()) && is_comment(*line))
      if (trim(*line) == version_2024_line) is_2024_ = true;
    if (!line || is_blank(*line))
      return fail(LoadErrc::truncated, line ? reader_.line() : reader_.line() + 1, "count",
                  "expected the number of entries");
    const std::string_view t = trim(*line);
    std::uint64_t n = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), n);
    if (ec != std::errc{} || ptr != t.data() + t.size() ||
        n > std::numeric_limits<std::int32_t>::max())
      return fail(LoadErrc::bad_value, reader_.line(), "count",
                  "expected a non-negative integer, found " + quote(*line));
    count_line_ = reader_.line();
    return static_cast<std::size_t>(n);
  }

  /// The next entry line (comments skipped), or `truncated` when the file ends first.
  /// `field` is called only to name the entry in an error.
  template <typename Field>
  std::expected<std::string_view, LoadError> entry(std::size_t index, std::size_t total,
                                                   Field&& field) {
    const std::optional<std::string_view> line = next_non_comment();
    if (!line || (is_blank(*line) && is_blank(reader_.rest())))
      return fail(LoadErrc::truncated, line ? reader_.line() : reader_.line() + 1, field(),
                  "the file ends after " + std::to_string(index) + " of " + std::to_string(total) +
                      " entries (count on line " + std::to_string(count_line_) + ")");
    if (is_blank(*line)) return fail(LoadErrc::bad_value, reader_.line(), field(), "empty line");
    return *line;
  }

  /// After the entries that were read: skips the rest of the `total` the count line gave
  /// (an agents file may list more agents than the team), then fails if any entry follows.
  std::expected<void, LoadError> end(std::size_t read, std::size_t total) {
    for (std::size_t i = read; i < total; ++i) next_non_comment();
    while (const std::optional<std::string_view> line = next_non_comment())
      if (!is_blank(*line))
        return fail(LoadErrc::bad_value, reader_.line(), "count",
                    "an entry beyond the " + std::to_string(total) + " the count on line " +
                        std::to_string(count_line_) + " gives: " + quote(*line));
    return {};
  }

  /// Parses one location: in range and passable.
  template <typename Field>
  std::expected<CellIndex, LoadError> location(std::string_view token, Field&& field) {
    const std::string_view t = trim(token);
    std::int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec == std::errc::invalid_argument || ptr != t.data() + t.size())
      return fail(LoadErrc::bad_value, reader_.line(), field(),
                  "expected a location (an integer), found " + quote(token));
    if (ec == std::errc::result_out_of_range || v < 0 ||
        static_cast<std::uint64_t>(v) >= map_.size())
      return fail(LoadErrc::bad_value, reader_.line(), field(),
                  "location " + std::string(t) + " is outside the " + std::to_string(map_.rows()) +
                      "x" + std::to_string(map_.cols()) + " map (" + std::to_string(map_.size()) +
                      " cells)");
    const auto cell = static_cast<CellIndex>(v);
    if (!map_.passable(cell)) {
      const Cell c = map_.cell(cell);
      return fail(LoadErrc::on_obstacle, reader_.line(), field(),
                  "location " + std::to_string(cell) + " (row " + std::to_string(c.row) + ", col " +
                      std::to_string(c.col) + ") is an obstacle");
    }
    return cell;
  }

  std::unexpected<LoadError> fail(LoadErrc code, std::size_t line, std::string field,
                                  std::string what) const {
    return std::unexpected(LoadError{code, file_, line, std::move(field), std::move(what)});
  }

  bool is_2024() const { return is_2024_; }
  std::size_t line() const { return reader_.line(); }
  std::size_t count_line() const { return count_line_; }
  /// Bytes left: bounds reservations, so a lying count cannot make us allocate.
  std::size_t bytes_left() const { return reader_.rest().size(); }

 private:
  /// The next line that is not a '#' comment, or nullopt at the end of the file.
  std::optional<std::string_view> next_non_comment() {
    std::optional<std::string_view> line;
    while ((line = reader_.next()) && is_comment(*line)) {
    }
    return line;
  }

  LineReader reader_;
  std::string file_;
  const GridMap& map_;
  std::size_t count_line_ = 0;
  bool is_2024_ = false;
};

std::expected<std::vector<CellIndex>, LoadError> read_agents(const TextFile& file,
                                                             const GridMap& map,
                                                             std::int32_t team_size,
                                                             bool& is_2024) {
  ListFile list(file, map);
  auto count = list.count();
  if (!count) return std::unexpected(count.error());
  is_2024 = is_2024 || list.is_2024();
  const auto team = static_cast<std::size_t>(team_size);
  if (*count < team)
    return list.fail(LoadErrc::bad_value, list.count_line(), "count",
                     "the file has " + std::to_string(*count) +
                         " agents, fewer than the json's teamSize " + std::to_string(team));
  std::vector<CellIndex> starts;
  starts.reserve(team);
  std::vector<std::int32_t> agent_at(map.size(), -1);  // who starts on each cell
  for (std::size_t a = 0; a < team; ++a) {
    auto field = [a] { return "agent " + std::to_string(a); };
    auto line = list.entry(a, team, field);
    if (!line) return std::unexpected(line.error());
    auto cell = list.location(*line, field);
    if (!cell) return std::unexpected(cell.error());
    if (agent_at[*cell] >= 0)
      return list.fail(LoadErrc::bad_value, list.line(), field(),
                       "starts on location " + std::to_string(*cell) + ", as agent " +
                           std::to_string(agent_at[*cell]) + " does");
    agent_at[*cell] = static_cast<std::int32_t>(a);
    starts.push_back(*cell);
  }
  if (auto ok = list.end(team, *count); !ok) return std::unexpected(ok.error());
  return starts;
}

std::expected<std::vector<std::vector<CellIndex>>, LoadError> read_tasks(const TextFile& file,
                                                                         const GridMap& map,
                                                                         bool& is_2024) {
  ListFile list(file, map);
  auto count = list.count();
  if (!count) return std::unexpected(count.error());
  is_2024 = is_2024 || list.is_2024();
  std::vector<std::vector<CellIndex>> tasks;
  tasks.reserve(std::min(*count, list.bytes_left() / 2));  // an entry takes at least 2 bytes
  for (std::size_t t = 0; t < *count; ++t) {
    auto task_field = [t] { return "task " + std::to_string(t); };
    auto line = list.entry(t, *count, task_field);
    if (!line) return std::unexpected(line.error());
    std::vector<CellIndex> errands;
    std::string_view rest = *line;
    for (std::size_t e = 0;; ++e) {
      const auto comma = rest.find(',');
      if (comma != std::string_view::npos && !is_2024)
        return list.fail(
            LoadErrc::bad_value, list.line(), task_field(),
            "a 2023 task is one location; comma-separated errands need the 2024 format "
            "(first line \"# version for LoRR 2024\")");
      auto field = [t, e] { return "task " + std::to_string(t) + ", errand " + std::to_string(e); };
      auto cell = list.location(rest.substr(0, comma), field);
      if (!cell) return std::unexpected(cell.error());
      errands.push_back(*cell);
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    tasks.push_back(std::move(errands));
  }
  if (auto ok = list.end(*count, *count); !ok) return std::unexpected(ok.error());
  return tasks;
}

std::filesystem::path resolve(const std::filesystem::path& dir, const std::string& name) {
  const std::filesystem::path p(name);
  return p.is_absolute() ? p : dir / p;
}

std::expected<LorrInstance, LoadError> load(const std::filesystem::path& json_file) {
  auto json_text = read_text_file(json_file);
  if (!json_text) return std::unexpected(std::move(json_text.error()));
  auto fields = parse_json(json_text->text, json_text->path.string());
  if (!fields) return std::unexpected(std::move(fields.error()));
  const std::filesystem::path dir = json_file.parent_path();

  LorrInstance inst;
  inst.team_size = fields->team_size;
  inst.num_tasks_reveal = fields->num_tasks_reveal;
  inst.task_assignment_strategy = std::move(fields->task_assignment_strategy);
  bool is_2024 = fields->says_2024;

  auto map_text = read_text_file(resolve(dir, fields->map_file));
  if (!map_text) return std::unexpected(std::move(map_text.error()));
  inst.map_file = map_text->path;
  // Named after the json's mapFile ("warehouse_large"), as load_movingai_map would name it.
  auto map = parse_movingai_text(map_text->text, inst.map_file.string(),
                                 std::filesystem::path(fields->map_file).stem().string());
  if (!map) return std::unexpected(std::move(map.error()));
  inst.map = std::move(*map);

  auto agent_text = read_text_file(resolve(dir, fields->agent_file));
  if (!agent_text) return std::unexpected(std::move(agent_text.error()));
  inst.agent_file = agent_text->path;
  auto agents = read_agents(*agent_text, inst.map, inst.team_size, is_2024);
  if (!agents) return std::unexpected(std::move(agents.error()));
  inst.agent_starts = std::move(*agents);

  auto task_text = read_text_file(resolve(dir, fields->task_file));
  if (!task_text) return std::unexpected(std::move(task_text.error()));
  inst.task_file = task_text->path;
  auto tasks = read_tasks(*task_text, inst.map, is_2024);
  if (!tasks) return std::unexpected(std::move(tasks.error()));
  inst.tasks = std::move(*tasks);
  inst.format_year = is_2024 ? 2024 : 2023;
  return inst;
}

}  // namespace

std::expected<LorrInstance, LoadError> load_lorr_instance(const std::filesystem::path& json_file) {
  try {
    return load(json_file);
  } catch (const std::exception& e) {  // bad_alloc, or a path that cannot be converted
    return std::unexpected(LoadError{LoadErrc::bad_value, json_file.string(), 0, {}, e.what()});
  }
}

}  // namespace hac::mapping
