// A read-only memory mapping of a whole file, for handing catalog images to the zero-copy
// reader. Host code: throws std::runtime_error when the file cannot be mapped.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>

namespace zenith::tools {

class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const std::byte> bytes() const { return {data_, size_}; }

 private:
  const std::byte* data_ = nullptr;
  std::size_t size_ = 0;
};

// The catalog `zenith` uses when none is given: $ZENITH_CATALOG, else the installed one,
// <directory of the running program>/../share/zenith/stars.zcat (also right in a build tree,
// where `zenith` is built into bin/).
std::filesystem::path default_catalog_path();

}  // namespace zenith::tools
