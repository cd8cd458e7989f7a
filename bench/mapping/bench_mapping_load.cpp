// bench_mapping_load [shared_dir] [repeats]
//
// Wall-clock time of each hac::mapping entry point on the shared data (default: the build's
// HAC_SHARED_DIR, 5 repeats; the median is reported, in milliseconds):
//   - load_movingai_map on warehouse_large.map (140x500),
//   - load_lorr_instance on the four LoRR instances (100,000 tasks each; 2024 ones gzip'd),
//   - generate_warehouse(default_warehouse_params()) and is_connected on it,
//   - OccupancyMap3D::from_grid on the generated warehouse (0.25 m) and on warehouse_large
//     (0.5 m), and the cost of one occupied() and one clearance() query.
// Prints one JSON line on stdout; exits 1 if anything fails to load.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "hac/mapping/lorr.hpp"
#include "hac/mapping/map_stats.hpp"
#include "hac/mapping/movingai.hpp"
#include "hac/mapping/occupancy3d.hpp"
#include "hac/mapping/warehouse_generator.hpp"

namespace {

using Clock = std::chrono::steady_clock;

/// Median wall time of `repeats` runs of `f`, in ms; `f` returns false on failure.
double median_ms(int repeats, const std::function<bool()>& f) {
  std::vector<double> times;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Clock::now();
    if (!f()) {
      std::fprintf(stderr, "bench_mapping_load: a load failed\n");
      std::exit(1);
    }
    times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

template <typename T>
bool report(const std::expected<T, hac::mapping::LoadError>& r) {
  if (!r) std::fprintf(stderr, "%s\n", r.error().message().c_str());
  return r.has_value();
}

}  // namespace

int main(int argc, char** argv) {
  namespace hm = hac::mapping;
  const std::filesystem::path shared = argc > 1 ? argv[1] : HAC_SHARED_DIR;
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;

  std::string json = "{\"bench\":\"mapping_load\",\"repeats\":" + std::to_string(repeats);
  auto add = [&json](const std::string& key, double ms) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f", ms);
    json += ",\"" + key + "\":" + buf;
  };

  add("warehouse_large_map_ms", median_ms(repeats, [&] {
        return report(hm::load_movingai_map(shared / "maps" / "warehouse_large.map"));
      }));
  const std::pair<const char*, const char*> instances[] = {
      {"tr23_warehouse_ms", "lorr/tr23_warehouse/TR23-warehouse_large.json"},
      {"tr23_sortation_ms", "lorr/tr23_sortation/TR23-sortation_large.json"},
      {"mr24_warehouse_ms", "lorr/mr24_warehouse/WAREHOUSE.json"},
      {"mr24_sortation_ms", "lorr/mr24_sortation/SORTATION.json"}};
  for (const auto& [key, path] : instances)
    add(key, median_ms(repeats, [&] { return report(hm::load_lorr_instance(shared / path)); }));

  std::expected<hm::GridMap, hm::LoadError> generated;
  add("generate_warehouse_ms", median_ms(repeats, [&] {
        generated = hm::generate_warehouse(hm::default_warehouse_params());
        return report(generated);
      }));
  add("is_connected_generated_ms",
      median_ms(repeats, [&] { return hm::is_connected(*generated); }));

  std::expected<hm::OccupancyMap3D, hm::LoadError> volume = std::unexpected(hm::LoadError{});
  add("occupancy3d_generated_0.25m_ms", median_ms(repeats, [&] {
        volume = hm::OccupancyMap3D::from_grid(*generated);
        return report(volume);
      }));
  const auto large = hm::load_movingai_map(shared / "maps" / "warehouse_large.map");
  if (!report(large)) return 1;
  hm::Occupancy3DParams half;
  half.resolution = 0.5;
  add("occupancy3d_warehouse_large_0.5m_ms",
      median_ms(1, [&] { return report(hm::OccupancyMap3D::from_grid(*large, half)); }));

  constexpr int queries = 1'000'000;
  double sink = 0;
  const auto t0 = Clock::now();
  for (int i = 0; i < queries; ++i)
    sink += volume->occupied((i % 997) * 0.1, (i % 751) * 0.1, (i % 40) * 0.1);
  const auto t1 = Clock::now();
  for (int i = 0; i < queries; ++i)
    sink += volume->clearance((i % 997) * 0.1, (i % 751) * 0.1, (i % 40) * 0.1);
  const auto t2 = Clock::now();
  add("occupied_query_ns", std::chrono::duration<double, std::nano>(t1 - t0).count() / queries);
  add("clearance_query_ns", std::chrono::duration<double, std::nano>(t2 - t1).count() / queries);
  json += sink < 0 ? ",\"sink\":0}" : "}";
  std::printf("%s\n", json.c_str());
  return 0;
}
