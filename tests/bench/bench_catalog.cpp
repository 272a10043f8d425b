// Catalog benchmarks: opening (full validation and CRC) of the default catalog, a 3 deg cone
// search, the per-frame observed-place context, and observed places of 100 stars. The default
// catalog is $ZENITH_CATALOG or the build tree's share/zenith/stars.zcat (two folders above
// this binary, tests/bench/).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <vector>

#include "catalog/astrometry.h"
#include "catalog/catalog.h"

namespace {

using zenith::catalog::CatalogStar;
using zenith::catalog::CatalogView;

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

const std::vector<std::byte>& catalog_image() {
  static const std::vector<std::byte> image = [] {
    std::filesystem::path path;
    if (const char* env = std::getenv("ZENITH_CATALOG"); env != nullptr && *env != '\0') {
      path = env;
    } else {
      path = std::filesystem::read_symlink("/proc/self/exe")
                 .parent_path()
                 .parent_path()
                 .parent_path() /
             "share" / "zenith" / "stars.zcat";
    }
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) {
      std::fprintf(stderr, "bench_catalog: cannot read %s (set ZENITH_CATALOG)\n", path.c_str());
      std::exit(1);
    }
    std::vector<std::byte> bytes(static_cast<std::size_t>(in.tellg()));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return bytes;
  }();
  return image;
}

CatalogView catalog() {
  auto view = CatalogView::open(catalog_image());
  if (!view) std::exit(1);
  return *view;
}

void add_size_counters(benchmark::State& state, const CatalogView& view) {
  state.counters["catalog_bytes"] = static_cast<double>(view.info().size_bytes);
  state.counters["stars"] = view.size();
  state.counters["bytes_per_star"] =
      static_cast<double>(view.info().size_bytes) / static_cast<double>(view.size());
}

void BM_CatalogOpen(benchmark::State& state) {
  for (auto _ : state) {
    auto view = CatalogView::open(catalog_image());
    benchmark::DoNotOptimize(view);
  }
  add_size_counters(state, catalog());
}
BENCHMARK(BM_CatalogOpen)->Unit(benchmark::kMillisecond);

void BM_ConeSearch3Deg(benchmark::State& state) {
  const CatalogView view = catalog();
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  std::vector<Eigen::Vector3d> dirs;
  for (int i = 0; i < 256; ++i)
    dirs.push_back(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized());
  std::vector<CatalogStar> out(4096);
  std::size_t i = 0;
  double found = 0.0;
  for (auto _ : state) {
    auto result = view.cone_search(dirs[i++ % dirs.size()], 3.0 * kRadPerDeg, out);
    found += static_cast<double>(result->count);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["stars_per_cone"] = found / static_cast<double>(state.iterations());
  add_size_counters(state, view);
}
BENCHMARK(BM_ConeSearch3Deg)->Unit(benchmark::kMicrosecond);

zenith::catalog::ObservingConditions seed_conditions() {
  zenith::catalog::ObservingConditions c;
  c.utc = *zenith::catalog::parse_utc_iso8601("2011-12-14T11:53:39.343Z");
  c.site = {38.5222 * kRadPerDeg, 121.3944 * kRadPerDeg, 50.0};
  c.weather = {1013.25, 5.0, 0.5, 0.55};
  return c;
}

void BM_ObservedPlaceContextInit(benchmark::State& state) {
  const auto conditions = seed_conditions();
  zenith::catalog::ObservedPlaceContext context;
  for (auto _ : state) {
    auto status = context.init(conditions);
    benchmark::DoNotOptimize(status);
  }
}
BENCHMARK(BM_ObservedPlaceContextInit)->Unit(benchmark::kMicrosecond);

// The 100 brightest stars around the seed's zenith (a mix of HIP stars with proper motion and
// parallax, and Tycho-2 stars without).
void BM_ObservedPlaces100Stars(benchmark::State& state) {
  const CatalogView view = catalog();
  zenith::catalog::ObservedPlaceContext context;
  if (!context.init(seed_conditions())) std::exit(1);
  auto zenith = context.icrs_from_ned(Eigen::Vector3d(0, 0, -1));
  std::vector<CatalogStar> stars(100);
  const Eigen::Vector3d dir(std::cos(zenith->dec_rad) * std::cos(zenith->ra_rad),
                            std::cos(zenith->dec_rad) * std::sin(zenith->ra_rad),
                            std::sin(zenith->dec_rad));
  auto found = view.cone_search(dir, 3.0 * kRadPerDeg, stars);
  if (!found || found->count != 100) std::exit(1);
  for (auto _ : state) {
    for (const CatalogStar& star : stars) {
      auto place = context.observed(star);
      benchmark::DoNotOptimize(place);
    }
  }
  state.SetItemsProcessed(state.iterations() * 100);
}
BENCHMARK(BM_ObservedPlaces100Stars)->Unit(benchmark::kMicrosecond);

}  // namespace
