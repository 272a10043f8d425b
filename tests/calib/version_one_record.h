// The calibration record fixture of version 1 (tests/data/calibration_record_v1.zcal, bytes the
// version-1 firmware stored; tests/data/README.md says how it was made), read for the record,
// store and daemon tests.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace zenith::calib::testing {

inline std::vector<std::byte> version_one_record() {
  const char* root = std::getenv("ZENITH_SOURCE_DIR");
  const std::string path =
      std::string(root != nullptr ? root : ".") + "/tests/data/calibration_record_v1.zcal";
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot open " << path << " (set ZENITH_SOURCE_DIR)";
  const std::vector<char> bytes{std::istreambuf_iterator<char>(in),
                                std::istreambuf_iterator<char>()};
  const auto* begin = reinterpret_cast<const std::byte*>(bytes.data());
  return {begin, begin + bytes.size()};
}

}  // namespace zenith::calib::testing
