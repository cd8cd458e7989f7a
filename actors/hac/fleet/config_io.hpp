#pragma once
/// \file
/// FleetConfig as YAML: reading (strict: unknown keys, wrong types and out-of-range values are
/// errors naming file, line, column and the dotted field), writing (round-trips, with a comment
/// per key), validation, and the small edits the command line makes (`--robot-mix`, `--set`).
/// The schema mirrors the structs of config.hpp key for key; docs/config.md describes it and
/// examples/configs/default.yaml is dump_config_yaml(FleetConfig{}). yaml-cpp stays inside
/// config_io.cpp: no exception leaves these functions. All functions are thread-safe (no
/// shared state).

#include <cstddef>
#include <expected>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hac/fleet/config.hpp"
#include "hac/fleet/results_io.hpp"

namespace hac::fleet {

/// What is wrong with a configuration, and where.
struct ConfigError {
  std::string file;        ///< path or source name; empty when the value came from no file
  std::size_t line = 0;    ///< 1-based; 0 when not known
  std::size_t column = 0;  ///< 1-based; 0 when not known
  std::string field;       ///< dotted path, e.g. "robot_classes[2].speed"; empty for syntax
  std::string what;        ///< one sentence saying what is wrong

  /// `file:line:col: field: what`, leaving out the parts that are empty or zero.
  std::string message() const;
};

/// Reads a YAML configuration file: the keys it names override FleetConfig{}'s defaults, then
/// the result is validated (validate_config), range errors pointing at the key's line.
/// Errors: the file cannot be read, YAML syntax, unknown or duplicate keys, a value of the
/// wrong type, a value out of range.
std::expected<FleetConfig, ConfigError> load_config_yaml(const std::filesystem::path& file);

/// Same, from text in memory; `source_name` stands for the file name in errors.
std::expected<FleetConfig, ConfigError> parse_config_yaml(std::string_view text,
                                                          std::string source_name);

/// The whole configuration as YAML, every key with a comment giving its meaning and unit.
/// parse_config_yaml(dump_config_yaml(c)) gives back `c` exactly (doubles are written in their
/// shortest round-trip form).
std::string dump_config_yaml(const FleetConfig& cfg);

/// Range-checks every numeric field and the relations between fields (deadline_min <=
/// deadline_max, shares that sum to more than 0, unique class names, distinct output files, a
/// map path for file maps, the warehouse generator's own checks...). `field` names the dotted
/// path; `file` and `line` are left empty.
std::expected<void, ConfigError> validate_config(const FleetConfig& cfg);

/// The files a run of `cfg` writes, each with the key that sets it: output (and the wall
/// statistics beside it), trace, series; unset ones left out.
std::vector<OutputFile> output_files(const FleetConfig& cfg);

/// One documented key of the schema, for help texts and docs.
struct ConfigKey {
  std::string path;   ///< dotted, e.g. "auction.lambda1"; classes as "robot_classes[].speed"
  std::string doc;    ///< meaning and unit
  std::string value;  ///< the value in `FleetConfig{}` as written in YAML
};

/// Every leaf key of the schema in file order, with its default.
std::vector<ConfigKey> config_keys();

/// Sets one key from the command line: `assignment` is `dotted.path=value`, the value in
/// YAML syntax (`auction.lambda1=0.7`, `map.warehouse.chargers=20`, `robot_classes[1].speed=2`,
/// `trace=run.jsonl`). Type errors and unknown keys as in parse_config_yaml (`file` is "--set");
/// ranges are left to validate_config.
std::expected<void, ConfigError> apply_config_override(FleetConfig& cfg,
                                                       std::string_view assignment);

/// Sets the class shares from `name:share,name:share,...` (e.g. "agv:0.5,drone:0.5"); classes
/// not named get share 0. Errors name an unknown class (listing the known ones), a share that
/// is not a number >= 0, a class named twice, or shares that sum to 0. `field` is
/// "robot_classes".
std::expected<void, ConfigError> apply_robot_mix(FleetConfig& cfg, std::string_view mix);

/// "generated", "movingai", "lorr".
std::string_view map_kind_name(MapSource::Kind kind);
/// The kind named `name` (as map_kind_name writes it), or nullopt.
std::optional<MapSource::Kind> map_kind_from_name(std::string_view name);
/// The allocator named `name` (as to_string(AllocatorKind) writes it), or nullopt.
std::optional<AllocatorKind> allocator_from_name(std::string_view name);
/// The map kind a file's extension implies: `.map` (or `.map.gz`) is movingai, `.json` is a
/// LoRR instance; nullopt for anything else.
std::optional<MapSource::Kind> map_kind_from_extension(const std::filesystem::path& file);

}  // namespace hac::fleet
