// SimSpec: the options of the `sim:` camera, the sky simulator as the daemon's camera, parsed
// from "key=value,key=value,...": the simulated sky's site, start time, frame interval and
// count, base attitude and weather, the truth camera's errors and the noise seed. These are
// the truth of the simulation only: the daemon still learns site, weather and base attitude
// from its serial input like on the ship. Keys, units and defaults: firmware/daemon/README.md.
#pragma once

#include <cstdint>
#include <string_view>

#include "calib/result.h"
#include "firmware/sim/sky_scene.h"
#include "hal/camera/sim/sim_camera.h"

namespace zenith::firmware::daemon {

enum class SimSpecError : std::uint8_t {
  kUnknownKey = 1,    // a key that is not in the list
  kBadValue,          // a value that is not a number (or ISO time) or out of its range
  kMissingUtc,        // no utc= given: the simulated sky needs a time
  kTimeScalesNeeded,  // utc after kLastDayOfDefaultTimeScales without tai_utc= and dut1=
};

const char* to_string(SimSpecError error);

struct SimSpec {
  SkyFrameSpec sky;                   // site, weather, base attitude, truth camera
  hal::sim::SimCameraConfig camera;   // render parameters, start time, interval, frame count
  double zero_point_e_per_s = 1.5e7;  // electrons per second of a V = 0 star
};

// Parses the options after "sim:". On error `bad_item` is the offending "key=value".
Status<SimSpecError> parse_sim_spec(std::string_view options, SimSpec& spec,
                                    std::string_view& bad_item);

}  // namespace zenith::firmware::daemon
