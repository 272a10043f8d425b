// The freestanding core on a Cortex-M7: opens the catalog image held in flash (catalog_image.S),
// runs a cone search, solves a 14-parameter calibration of a synthetic star set with a known
// truth and round-trips its flash record, all in static memory and without a heap (no_heap.cpp
// makes any allocation a link error). The exit code (zenith_m7_exit_code, see startup.cpp) names
// the first failed step; 0 when every step did what it should.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "calib/calibration.h"
#include "calib/calibration_params.h"
#include "calib/projection.h"
#include "catalog/catalog.h"

extern "C" const std::byte zenith_m7_catalog_image[];
extern "C" const std::byte zenith_m7_catalog_image_end[];

namespace {

using namespace zenith;

// Exit codes: the step that failed.
enum Step : int {
  kOk = 0,
  kCatalogOpen = 1,
  kConeSearch = 2,
  kConeOrder = 3,
  kSolve = 4,
  kSolutionInvalid = 5,
  kParametersOff = 6,
  kRecord = 7,
};

// The calibration's memory is static: the workspace in AXI SRAM, the solution (with its
// per-star residuals) in SRAM1-3, as it does not fit beside the workspace (stm32h7.ld).
calib::CalibrationWorkspace g_workspace;
__attribute__((section(".sram123"))) calib::CalibrationSolution g_solution;
std::array<catalog::CatalogStar, 32> g_cone_stars;

// Orion's belt (Alnilam, ICRS): the brightest stars within 5 deg come first.
int check_catalog() {
  const std::span<const std::byte> image(
      zenith_m7_catalog_image,
      static_cast<std::size_t>(zenith_m7_catalog_image_end - zenith_m7_catalog_image));
  const auto view = catalog::CatalogView::open(image);
  if (!view) return kCatalogOpen;
  constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
  const double ra_rad = 84.0533889 * kRadPerDeg;
  const double dec_rad = -1.2019191 * kRadPerDeg;
  const Eigen::Vector3d centre(std::cos(dec_rad) * std::cos(ra_rad),
                               std::cos(dec_rad) * std::sin(ra_rad), std::sin(dec_rad));
  const auto found = view->cone_search(centre, 5.0 * kRadPerDeg, g_cone_stars);
  if (!found || found->count < 5) return kConeSearch;
  for (std::size_t i = 1; i < found->count; ++i) {
    if (g_cone_stars[i].vmag < g_cone_stars[i - 1].vmag) return kConeOrder;
  }
  return kOk;
}

// A 6 x 5 grid of stars over the 768 x 576 frame, seen from a level base through a camera
// whose mapping is a known 14-parameter model: the solve must give that model back.
int check_calibration() {
  calib::ModelParams truth;
  truth.model = calib::CalibrationModel::kFourteenParameter;
  truth.a = 1.2e-3;
  truth.b = -2.5e-3;
  truth.c = 3.1;
  truth.d = 2.4e-3;
  truth.e = -0.8e-3;
  truth.f = -1.7;
  truth.k14 = 2e-7;
  truth.k15 = -1e-7;
  truth.k16 = 3e-7;
  truth.k17 = 4e-9;
  truth.k24 = -2e-7;
  truth.k25 = 1.5e-7;
  truth.k26 = -1e-7;
  truth.k27 = -3e-9;
  const calib::SolveOptions options;  // the 14-parameter model and the seed's optics
  std::array<calib::StarObservation, 30> stars{};
  for (std::size_t k = 0; k < stars.size(); ++k) {
    const Eigen::Vector2d measured_px(-370.0 + 148.0 * static_cast<double>(k % 6),
                                      -270.0 + 135.0 * static_cast<double>(k / 6));
    const Eigen::Vector2d reference_px = calib::reference_from_measured(truth, measured_px);
    stars[k].star_id = static_cast<std::uint32_t>(k + 1);
    stars[k].measured_px = measured_px;
    // Level base: ned and base coincide.
    stars[k].dir_ned = calib::base_from_reference(reference_px, options.optics);
  }
  const std::array<calib::FrameObservation, 1> frames{};
  if (!calib::solve_calibration(stars, frames, options, g_workspace, g_solution)) return kSolve;
  if (!g_solution.quality.valid()) return kSolutionInvalid;
  for (const Eigen::Vector2d& probe_px :
       {Eigen::Vector2d(-383.5, -287.5), Eigen::Vector2d(0, 0), Eigen::Vector2d(383.5, 287.5)}) {
    const Eigen::Vector2d error_px = calib::reference_from_measured(g_solution.params, probe_px) -
                                     calib::reference_from_measured(truth, probe_px);
    if (!(error_px.norm() < 1e-6)) return kParametersOff;
  }
  // The record the device keeps in flash, written and read back.
  const auto params = calib::CalibrationParams::from_solution(g_solution, options.optics);
  std::array<std::byte, calib::kCalibrationRecordSize> record{};
  params.serialise(record);
  const auto parsed = calib::CalibrationParams::parse(record);
  if (!parsed || !(*parsed == params)) return kRecord;
  const auto measured = parsed->measured_from_base(parsed->base_from_measured({100.0, -50.0}));
  if (!measured || !((*measured - Eigen::Vector2d(100.0, -50.0)).norm() < 1e-6)) return kRecord;
  return kOk;
}

}  // namespace

int main() {
  if (const int step = check_catalog(); step != kOk) return step;
  return check_calibration();
}
