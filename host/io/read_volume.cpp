// read_volume: the reader chosen by file name.
#include <clrender/io.hpp>
#include <filesystem>

#include "io/volume_io.hpp"

namespace clrender {

Volume read_volume(const std::string& path, const ReadOptions& options) {
  const std::string name = io::lower(std::filesystem::path(path).filename().string());
  auto ends_with = [&](const char* suffix) {
    const std::size_t n = std::char_traits<char>::length(suffix);
    return name.size() >= n && name.compare(name.size() - n, n, suffix) == 0;
  };
  if (ends_with(".nrrd") || ends_with(".nhdr")) return read_nrrd(path, options);
  if (ends_with(".nii") || ends_with(".nii.gz")) return read_nifti(path, options);
  if (ends_with(".mhd") || ends_with(".mha")) return read_metaimage(path, options);
  // A folder is a DICOM series (one named like a file of another format is
  // refused by that format's reader as a folder).
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return read_dicom(path, options);
  if (ends_with(".dcm") || ends_with(".dicom") || ends_with(".ima") || io::looks_like_dicom(path)) {
    return read_dicom(path, options);
  }
  const char* supported =
      "supported: .nrrd, .nhdr, .nii, .nii.gz, .mhd, .mha, DICOM (a folder, .dcm or a file "
      "starting as DICOM does); raw files need --raw-dims";
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext.empty())
    io::fail(path, std::string("unsupported volume format: no extension (") + supported + ")");
  io::fail(path, "unsupported volume format '" + ext + "' (" + supported + ")");
}

}  // namespace clrender
