// What `zenith attitude --calib` does to one frame, shared with host tools that put many frames
// through the same code (tools/integrity): the pattern database it opens, the pipeline
// configuration it uses, and one frame identified around its prior with the calibration applied,
// as the JSON object the command prints (valid, heading/pitch/roll, sigma, consistency,
// stars_excluded, identification; or error). Host code: failures throw CommandError.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "calib/calibration_params.h"
#include "catalog/catalog.h"
#include "catalog/lost_in_space/pattern_database.h"
#include "firmware/pipeline/frame_pipeline.h"
#include "hal/camera.h"
#include "tools/zenith/mapped_file.h"

namespace zenith::tools {

// The calibration record at `path` (what `zenith calibrate -o` wrote).
calib::CalibrationParams load_calibration(const std::string& path);

// The pattern database of --patterns, or patterns.zpat beside the catalog in use.
class OpenPatterns {
 public:
  OpenPatterns(const std::string& path, const std::string& catalog_path,
               const catalog::CatalogView& catalog);
  const catalog::PatternDatabaseView& view() const { return view_; }

 private:
  std::unique_ptr<MappedFile> file_;
  catalog::PatternDatabaseView view_;
};

// The pipeline configuration of `zenith attitude --calib`: the record's optics, --prior-radius.
firmware::PipelineConfig prior_pipeline_config(const calib::CalibrationParams& params,
                                               double prior_radius_deg);

// One frame through `pipeline` (made with prior_pipeline_config, the calibration set for
// identification): process() and the gated attitude, as the command's per-frame JSON. With
// `fit_focal_length` (a nominal calibration: an optics file may be a few per cent off, which
// would fail the consistency gate or pull the boresight) the attitude is solved at the focal
// length the identified stars measure ("focal_scale" in the JSON), as lost in space does.
nlohmann::json prior_frame_attitude(firmware::FramePipeline& pipeline, const hal::FrameView& frame,
                                    const firmware::FrameContext& context,
                                    const calib::CalibrationParams& params,
                                    firmware::FrameStars& stars, bool fit_focal_length = false);

}  // namespace zenith::tools
